"""Low runs: the low level walking from its state towards the current target."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from subgoal.learners.ddqn import GoalDDQN
from subgoal.worlds.core import FORWARD, N_ACTIONS, World

HorizonUnit = Literal["forward", "steps"]


@dataclass
class LowRun:
    """One low run: the poses visited (start included), the actions, and whether it arrived."""

    poses: list[int]
    actions: list[int]
    achieved: bool


@dataclass
class LowLog:
    """The low transitions of one episode in order, and how its runs went."""

    states: list[int] = field(default_factory=list)
    actions: list[int] = field(default_factory=list)
    nexts: list[int] = field(default_factory=list)
    goals: list[int] = field(default_factory=list)
    runs: int = 0
    successes: int = 0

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


def run_low(
    world: World,
    low: GoalDDQN,
    start: int,
    target: int,
    horizon: int,
    unit: HorizonUnit,
    steps_left: int,
    epsilon: float,
    rng: np.random.Generator | None,
    goal_of: list[int],
    record: list | None = None,
    target_key: int | None = None,
) -> LowRun:
    """Walk epsilon-greedily from ``start`` towards goal id ``target``.

    The budget (thesis §4.3, original-code.md §2.0): with ``unit="forward"`` at
    most ``horizon`` forward moves and ``2 * horizon`` actions, what "low horizon
    4" meant in the original code; with ``unit="steps"`` at most ``horizon``
    primitive actions, as the thesis's pseudo-code words it. The run also ends
    when the target is reached or the episode's ``steps_left`` are spent.
    Arrival means ``goal_of[pose] == target_key`` (default: the target itself), so
    a caller can accept any pose on the target's cell. ``record``, if given,
    receives the pose after every step.
    """
    key = target if target_key is None else target_key
    max_actions = min(2 * horizon if unit == "forward" else horizon, steps_left)
    poses, actions = [start], []
    pose, forwards, achieved = start, 0, False
    nxt = world.next_pose
    while len(actions) < max_actions and forwards < horizon:
        if rng is not None and rng.random() < epsilon:
            action = int(rng.integers(N_ACTIONS))
        else:
            action = low.act(pose, target)
        pose = int(nxt[pose, action])
        actions.append(action)
        poses.append(pose)
        if record is not None:
            record.append(pose)
        if unit == "forward" and action == FORWARD:
            forwards += 1
        if goal_of[pose] == key:
            achieved = True
            break
    return LowRun(poses, actions, achieved)
