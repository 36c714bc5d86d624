"""Low runs: the low level walking from its state towards the current target."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from subgoal.hierarchy.lockstep import Episode, Read, alone
from subgoal.learners.ddqn import GoalDDQN, best_action
from subgoal.worlds.core import FORWARD, N_ACTIONS, N_DIRS, World

HorizonUnit = Literal["forward", "steps"]


@dataclass
class LowRun:
    """One low run: the poses visited (start included), the actions, and whether it arrived; on a
    continuous world also its continuous trajectory (``continuous_low.Trajectory``)."""

    poses: list[int]
    actions: list[int]
    achieved: bool
    trajectory: Any = None


@dataclass
class LowLog:
    """The low transitions of one episode in order, and how its runs went."""

    states: list[int] = field(default_factory=list)
    actions: list[int] = field(default_factory=list)
    nexts: list[int] = field(default_factory=list)
    goals: list[int] = field(default_factory=list)
    runs: int = 0
    successes: int = 0
    trajectories: list = field(default_factory=list)

    @property
    def steps(self) -> int:
        return len(self.actions)

    def add(self, run: LowRun, target: int) -> None:
        self.runs += 1
        self.successes += run.achieved
        self.states += run.poses[:-1]
        self.actions += run.actions
        self.nexts += run.poses[1:]
        self.goals += [target] * len(run.actions)
        if run.trajectory is not None:
            self.trajectories.append(run.trajectory)


class LowLevel:
    """The low-level policy bound to its world, learner and horizon: one ``run`` per low run
    (Algorithm 4 l. 19-29).

    The budget (thesis §4.3, docs/reference/original-code.md): with ``unit="forward"`` at most ``horizon``
    forward moves and ``2 * horizon`` actions, what "low horizon 4" meant in the original code;
    with ``unit="steps"`` at most ``horizon`` primitive actions, as the thesis's pseudo-code words it.

    Args:
        world: The world walked.
        learner: The goal-conditioned DDQN that picks the greedy actions.
        horizon: H_l.
        unit: What ``horizon`` counts.
    """

    def __init__(self, world: World, learner: GoalDDQN, horizon: int, unit: HorizonUnit):
        self.world, self.learner, self.horizon, self.unit = world, learner, horizon, unit
        poses = np.arange(world.n_poses)
        self.goal_of: list[int] = world.goal_of_pose(poses).tolist()
        self.cell_of: list[int] = (poses // N_DIRS).tolist()

    def run(self, *args, **kwargs) -> LowRun:
        """``walk`` (its arguments), its reads answered at once."""
        return alone(self.walk(*args, **kwargs))

    def walk(
        self,
        start: int,
        target: int,
        steps_left: int,
        epsilon: float = 0.0,
        rng: np.random.Generator | None = None,
        target_cell: int | None = None,
        record: list | None = None,
        break_loops: bool = False,
    ) -> Episode[LowRun]:
        """Walk epsilon-greedily (``rng`` given) or greedily from ``start`` towards goal id ``target``,
        yielding each Q row it has not seen since the last update (``lockstep.py``).

        The run ends when the target is reached, the budget or the episode's ``steps_left`` are
        spent. With ``target_cell`` any pose on that cell arrives. ``record``, if given, receives
        the pose after every step. With ``break_loops`` (a greedy run), back on a pose it has stood
        on, the run takes the best action it has not yet taken from there: a deterministic run
        would go round the same loop, or into the same wall, until its budget is spent."""
        horizon = self.horizon
        forward_only = self.unit == "forward"
        max_actions = min(2 * horizon if forward_only else horizon, steps_left)
        arrived, key = (self.cell_of, target_cell) if target_cell is not None else (self.goal_of, target)
        poses, actions = [start], []
        pose, forwards, achieved = start, 0, False
        learner, nxt, slip = self.learner, self.world.next_pose, self.world.slip
        taken: dict[int, set[int]] | None = {} if break_loops else None
        while len(actions) < max_actions and forwards < horizon:
            if rng is not None and rng.random() < epsilon:
                action = int(rng.integers(N_ACTIONS))
            else:
                q = learner.known_q(pose, target)
                if q is None:
                    q = learner.remember_q(pose, target, (yield Read(learner.numpy_q, (pose, target))))
                if taken is None:
                    action = best_action(q)
                else:
                    tried = taken.setdefault(pose, set())
                    action = best_action(q, tried)
                    tried.add(action)
            pose = int(nxt[pose, self.world.slipped(action) if slip else action])
            actions.append(action)
            poses.append(pose)
            if record is not None:
                record.append(pose)
            if forward_only and action == FORWARD:
                forwards += 1
            if arrived[pose] == key:
                achieved = True
                break
        return LowRun(poses, actions, achieved)

    def reached(self, pose: int, entry: int, final: bool, by_cell: bool) -> bool:
        """Whether ``pose`` reaches a stack entry: the goal exactly, a subgoal exactly or, with
        ``by_cell``, on its cell."""
        if final or not by_cell:
            return self.goal_of[pose] == entry
        return self.cell_of[pose] == int(self.world.goal_cell(entry))
