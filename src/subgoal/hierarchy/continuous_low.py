"""The low level of a hierarchy on a continuous world: goal-conditioned SAC walking the ball
toward a cell's centre, under the same goal stack, reachability and vicinity as on the grid.

The hierarchy sees the continuous world through its cells (``worlds/cells.py``): its states and
subgoals are the cells of a grid ``World`` laid over the maze (every state faces direction 0, so a
pose goal stands for its cell), and nothing above the low level changes. ``ContinuousLowLevel``
stands in for ``LowLevel``: it keeps the ball's physical state between the runs of an episode,
walks it toward the centre of the target's cell (the episode's goal: the goal position itself) for
at most ``horizon`` primitive steps, and returns the cells it passed as the run's poses, with the
run's continuous trajectory for learning.
A subgoal counts as reached within the environment's success radius of its cell's centre (or, with
``subgoal_match: cell``, anywhere on its cell); the goal within that radius of the goal position.

``ContinuousLowLearner`` is the SAC with its hindsight relabelling over the episode ('future' goals
among the positions the episode reached later), in the shape the hierarchy's learners expect.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from subgoal.errors import UsageError
from subgoal.hierarchy.low_run import LowRun
from subgoal.learners.continuous_sac import ContinuousSACConfig, GoalSAC, store_with_hindsight
from subgoal.learners.her import HERConfig
from subgoal.worlds.core import N_DIRS, World


@dataclass
class Trajectory:
    """One continuous low run: observations (T + 1, 4), actions (T, 2), the position aimed at."""

    obs: np.ndarray
    actions: np.ndarray
    target: np.ndarray


@dataclass
class LowStats:
    loss: float = float("nan")


def horizon_steps(world, cells: int) -> int:
    """H_l in primitive steps: the fewest steps that carry the ball ``cells`` cell sides from rest
    (the lower bound's own speed rule), doubled for the turns and the braking a path needs."""
    reach = world.steps_for_distance(cells * world.cells.cell_size)
    return 2 * int(reach)


class ContinuousLowLearner:
    """The low level's SAC and its replay, as ``HierarchyLearners`` drives a low learner.

    Args:
        world: The continuous world (its features and success rule).
        grid: The grid ``World`` of its cells (goal ids to cells).
        cfg: The SAC's configuration.
        her: The hindsight relabelling over each episode's low transitions.
        rngs: The agent's streams: ``"replay"`` (minibatches), ``"explore"`` (hindsight goals).
    """

    def __init__(
        self, world, grid: World, cfg: ContinuousSACConfig, her: HERConfig, rngs: dict[str, np.random.Generator]
    ):
        self.world, self.grid, self.cfg, self.her = world, grid, cfg, her
        self._her_rng = rngs["explore"]
        n_in = world.features(np.zeros((1, 4)), np.zeros((1, 2))).shape[-1]
        self.sac = GoalSAC(n_in, 2, cfg, rngs["replay"])
        self.buffer = self.sac.buffer
        self.env_steps = 0
        self._pending = 0  # environment steps stored since the last update
        self.version = 0

    @property
    def gamma(self) -> float:
        return self.cfg.gamma

    def store_trajectories(self, runs: list[Trajectory]) -> None:
        """An episode's low runs: each transition toward its run's target, and 'future' copies
        toward positions reached later in the episode."""
        if not runs:
            return
        obs = np.concatenate([r.obs[:-1] for r in runs])
        nexts = np.concatenate([r.obs[1:] for r in runs])
        actions = np.concatenate([r.actions for r in runs]).astype(np.float32)
        targets = np.concatenate([np.repeat(r.target[None], len(r.actions), axis=0) for r in runs])
        store_with_hindsight(self.sac, self.world, obs, nexts, actions, targets, self.her, self._her_rng)
        self.env_steps += len(obs)
        self._pending += len(obs)

    def act(self, x: np.ndarray, rng: np.random.Generator | None) -> np.ndarray:
        if rng is not None and self.env_steps < self.cfg.learning_starts:
            return rng.uniform(-1.0, 1.0, size=(len(x), 2)).astype(np.float32)
        return self.sac.act(x, rng)

    def update(self, n_steps: int | None = None) -> LowStats:
        n = int(round(self._pending * self.cfg.updates_per_step)) if n_steps is None else n_steps
        self._pending = 0
        if self.env_steps < self.cfg.learning_starts:
            return LowStats()
        stats = self.sac.update(n)
        self.version += 1
        return LowStats(loss=stats.critic_loss)

    def update_async(self, n_steps: int | None = None) -> Callable[[], LowStats]:
        stats = self.update(n_steps)
        return lambda: stats

    def expected_steps(self, poses, goals) -> np.ndarray:
        """The critics' value of the greedy action from a cell's centre at rest toward a goal cell's
        centre, read as steps as the grid's low level reads its own (-1 a step, discount gamma)."""
        cells = self.world.cells
        start = cells.centre(np.asarray(poses, dtype=np.int64) // N_DIRS)
        target = cells.centre(self.grid.goal_cell(np.asarray(goals, dtype=np.int64)))
        obs = np.concatenate([start, np.zeros_like(start)], axis=-1)
        x = self.world.features(obs, target)
        q = self.sac.q_min(x, self.sac.act(x))
        cost, g = np.maximum(-q, 0.0), self.cfg.gamma
        if g >= 1.0:
            return 1.0 + cost
        # a goal d steps away is worth -(1 - g^(d-1)) / (1 - g)
        return 1.0 + np.log(np.maximum(1.0 - (1.0 - g) * cost, 1e-6)) / np.log(g)

    def run_updates_in_process(self, threads: int) -> None:
        raise UsageError(
            "the continuous low level takes its gradient steps in this process: protocol.update_process must be false"
        )

    def close(self) -> None:  # nothing runs elsewhere
        return None

    def state_dict(self) -> dict:
        return {"sac": self.sac.state_dict(), "env_steps": self.env_steps, "pending": self._pending}

    def load_state_dict(self, state: dict) -> None:
        self.sac.load_state_dict(state["sac"])
        self.env_steps, self._pending = int(state["env_steps"]), int(state["pending"])
        self.version += 1


class ContinuousLowLevel:
    """``LowLevel``'s counterpart on a continuous world (see the module's docstring).

    Args:
        world: The continuous world.
        grid: The grid ``World`` of its cells, in ``"position"`` goal mode.
        learner: The low level's SAC.
        horizon: H_l in primitive steps.
    """

    def __init__(self, world, grid: World, learner: ContinuousLowLearner, horizon: int):
        self.world, self.grid, self.learner, self.horizon = world, grid, learner, horizon
        poses = np.arange(grid.n_poses)
        self.goal_of: list[int] = grid.goal_of_pose(poses).tolist()
        self.cell_of: list[int] = (poses // N_DIRS).tolist()
        self._sim = world.batch(1)
        self._obs = np.zeros(4)
        self._goal_xy = np.zeros(2)
        self._goal_id = -1
        self.positions: list[np.ndarray] = []  # the episode's positions, for pictures

    def begin(self, start_xy: np.ndarray, goal_xy: np.ndarray) -> tuple[int, int]:
        """Put the ball at ``start_xy`` at rest for an episode toward ``goal_xy``; the episode's
        start pose and goal id on the grid of cells."""
        self._obs = self._sim.reset(np.asarray(start_xy, dtype=np.float64)[None])[0]
        self._goal_xy = np.asarray(goal_xy, dtype=np.float64)
        start_cell, goal_cell = self.world.cells.cell_of(np.stack([self._obs[:2], self._goal_xy])).tolist()
        self._goal_id = int(self.goal_of[goal_cell * N_DIRS])
        self.positions = [self._obs[:2].copy()]
        return start_cell * N_DIRS, self._goal_id

    def _aim(self, target: int) -> np.ndarray:
        if target == self._goal_id:
            return self._goal_xy
        return self.world.cells.centre(np.array(self.grid.goal_cell(np.array(target))))

    def run(
        self,
        start: int,
        target: int,
        steps_left: int,
        epsilon: float = 0.0,
        rng: np.random.Generator | None = None,
        target_cell: int | None = None,
        record: list | None = None,
        break_loops: bool = False,
    ) -> LowRun:
        """Walk from the ball's state toward goal id ``target`` (sampling the actor with ``rng``,
        else greedily) until it arrives or ``horizon`` or ``steps_left`` steps are spent. With
        ``target_cell`` any position on that cell arrives. ``epsilon`` and ``break_loops`` are the
        grid's: a stochastic actor explores by itself, and a continuous run does not stand on the
        same state twice."""
        world, learner = self.world, self.learner
        aim = self._aim(target)
        by_cell = target_cell is not None and target != self._goal_id  # a subgoal matched by its cell
        obs, actions, poses = [self._obs], [], [start]
        achieved = False
        for _ in range(min(self.horizon, steps_left)):
            action = learner.act(world.features_one(obs[-1], aim), rng)[0]
            nxt = self._sim.step_one(action)
            obs.append(nxt)
            actions.append(action)
            x, y = float(nxt[0]), float(nxt[1])
            cell = world.cells.cell_of_point(x, y)
            poses.append(cell * N_DIRS)
            self.positions.append(nxt[:2])
            if record is not None:
                record.append(poses[-1])
            achieved = cell == target_cell if by_cell else world.reached_one(x, y, aim)
            if achieved:
                break
        self._obs = obs[-1]
        trajectory = Trajectory(np.asarray(obs), np.asarray(actions, dtype=np.float32), aim.copy())
        return LowRun(poses, [0] * len(actions), achieved, trajectory)

    # what an episode calls (``lockstep.py``): a continuous run reads nothing in shared calls, and
    # its episodes run one at a time on the ball's one simulation
    walk = run

    def reached(self, pose: int, entry: int, final: bool, by_cell: bool) -> bool:
        """Whether the ball, where it stands now (at ``pose``), reaches a stack entry."""
        if final:
            return bool(self.world.reached(self._obs[None, :2], self._goal_xy[None])[0])
        if by_cell:
            return self.cell_of[pose] == int(self.grid.goal_cell(entry))
        return bool(self.world.reached(self._obs[None, :2], self._aim(entry)[None])[0])
