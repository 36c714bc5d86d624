"""MuJoCo PointMaze (Gymnasium-Robotics) as a continuous world, seen through its cells.

A ``PointMazeWorld`` takes the environment as Gymnasium-Robotics builds it — its MuJoCo model,
its map, its success rule (``compute_reward``: within 0.45 of the goal) — and adds only what the
harness needs: start and goal draws on random streams of our own, many episodes stepped side by
side on one model (``PointMassBatch``), the cells of ``worlds/cells.py`` and a lower bound on any
episode's steps. The environment itself is not changed: ``PointMassBatch`` steps each copy exactly
as ``PointEnv.step`` does (tested equal, step by step, to ``env.step``), without Gymnasium's
per-step wrapper overhead (``benchmarks/point_maze_speed.py`` times both).

Worlds: Gymnasium-Robotics' ``PointMaze_UMaze-v3``, ``PointMaze_Medium-v3`` and
``PointMaze_Large-v3`` with their registered step limits, and ``PointMaze_NAME`` for any grid
world NAME of ours (say ``PointMaze_BraidMaze-17x13-s0``): its map walled round, one metre a cell.
MuJoCo is imported only when such a world is built, so the grid worlds need neither package.
"""

from __future__ import annotations

import contextlib
import io
import math
from functools import cached_property
from pathlib import Path

import numpy as np

from subgoal.errors import UsageError
from subgoal.worlds.cells import CellMap
from subgoal.worlds.layout import Layout

PREFIX = "PointMaze_"
# Gymnasium-Robotics' own mazes and their registered step limits (``max_episode_steps``).
NATIVE = {"PointMaze_UMaze-v3": 300, "PointMaze_Medium-v3": 600, "PointMaze_Large-v3": 800}
GIANT = "PointMaze_BraidMaze-17x13-s0"  # ours, listed: 19x15 with its walls, as the giant mazes' 16x12 is large
STEPS_PER_CELL = 800 / 19  # the Large maze's limit over its longest cell path (19 moves), for maps of ours
MAX_SPEED = 5.0  # PointEnv clips each velocity component to [-5, 5] before every step
POSITION_NOISE = 0.25  # PointMaze's reset noise, in cells: uniform in +-0.25 of the cell's centre
INSTALL_HINT = "the continuous worlds need the 'continuous' extra: pip install -e '.[continuous]'"


def is_point_maze(name: str) -> bool:
    return name.startswith(PREFIX)


def _gym():
    try:
        import gymnasium as gym

        # its import prints a notice about the Adroit hand's rewards, nothing of PointMaze's
        with contextlib.redirect_stderr(io.StringIO()):
            import gymnasium_robotics
    except ImportError:
        raise UsageError(INSTALL_HINT) from None
    gym.register_envs(gymnasium_robotics)
    return gym


def walled(walls: np.ndarray) -> np.ndarray:
    """A grid world's walls with a wall all round: the map of its PointMaze (True a wall)."""
    return np.pad(np.asarray(walls, dtype=bool), 1, constant_values=True)


def _native_map(name: str) -> list[list[int]]:
    _gym()
    from gymnasium_robotics.envs.maze import maps

    return {
        "PointMaze_UMaze-v3": maps.U_MAZE,
        "PointMaze_Medium-v3": maps.MEDIUM_MAZE,
        "PointMaze_Large-v3": maps.LARGE_MAZE,
    }[name]


def point_maze_layout(name: str, grid: Layout | None = None) -> Layout:
    """A continuous world's map as a grid layout (1 a wall): Gymnasium-Robotics' own maze, or for
    ``PointMaze_NAME`` the grid world NAME's layout ``grid`` walled round."""
    if name in NATIVE:
        return Layout(name, np.array(_native_map(name)) == 1)
    if grid is None:
        raise UsageError(f"{name} is a grid world's map as a PointMaze: give that world's layout")
    return Layout(name, walled(grid.walls))


def step_limit(layout: Layout) -> int:
    """A continuous world's step limit: its registered one, or for a map of ours as many steps a
    cell of its longest cell path as the Large maze's 800 over its 19, rounded up to 100."""
    return NATIVE.get(layout.name) or _step_limit(CellMap(layout.walls, 1.0))


def make_point_maze_env(layout: Layout):
    """The Gymnasium-Robotics environment of a continuous world's layout."""
    gym = _gym()
    if layout.name in NATIVE:
        env = gym.make(layout.name, continuing_task=False).unwrapped
    else:
        maze_map = layout.walls.astype(int).tolist()
        env = gym.make("PointMaze_UMaze-v3", maze_map=maze_map, continuing_task=False).unwrapped
    # The maze's MuJoCo model is written to a file in the temporary folder and loaded from it; the
    # library leaves the file behind, one for every environment made.
    Path(env.tmp_xml_file_path).unlink(missing_ok=True)
    return env


def _step_limit(cells: CellMap) -> int:
    return int(math.ceil(STEPS_PER_CELL * max(cells.diameter(), 1) / 100) * 100)


class PointMassBatch:
    """``n`` PointMaze episodes stepped side by side on one MuJoCo model.

    Each copy's step is ``PointEnv.step``'s: the action clipped to [-1, 1], the velocity clipped
    to [-5, 5] and set with ``mj_forward``, the action as control, one ``mj_step``. Observations
    are PointMaze's: (x, y, vx, vy).
    """

    def __init__(self, model, n: int):
        import mujoco

        self._mujoco, self.model = mujoco, model
        self.datas = [mujoco.MjData(model) for _ in range(n)]
        self.obs = np.zeros((n, 4))

    def reset(self, starts: np.ndarray) -> np.ndarray:
        mujoco = self._mujoco
        for data, xy in zip(self.datas, np.asarray(starts, dtype=np.float64)):
            mujoco.mj_resetData(self.model, data)
            data.qpos[:] = xy
            data.qvel[:] = 0.0
            mujoco.mj_forward(self.model, data)
        self.obs[: len(starts), :2] = starts
        self.obs[: len(starts), 2:] = 0.0
        return self.obs[: len(starts)].copy()

    def _advance(self, data, ax: float, ay: float) -> None:
        mujoco = self._mujoco
        vx, vy = data.qvel.tolist()
        data.qvel[:] = (min(max(vx, -MAX_SPEED), MAX_SPEED), min(max(vy, -MAX_SPEED), MAX_SPEED))
        mujoco.mj_forward(self.model, data)
        data.ctrl[:] = (min(max(ax, -1.0), 1.0), min(max(ay, -1.0), 1.0))
        mujoco.mj_step(self.model, data)
        mujoco.mj_rnePostConstraint(self.model, data)

    def step(self, actions: np.ndarray, which: np.ndarray | None = None) -> np.ndarray:
        """Step the copies ``which`` (all by default) with their actions; their new observations."""
        which = np.arange(len(actions)) if which is None else which
        for i, (ax, ay) in zip(which.tolist(), np.asarray(actions, dtype=np.float64).tolist()):
            data = self.datas[i]
            self._advance(data, ax, ay)
            self.obs[i] = (*data.qpos, *data.qvel)
        return self.obs[which].copy()

    def step_one(self, action: np.ndarray) -> np.ndarray:
        """``step`` of the first copy alone, without the batch's array handling: a training
        episode's every step."""
        data = self.datas[0]
        self._advance(data, *np.asarray(action, dtype=np.float64).tolist())
        obs = self.obs[0]
        obs[:] = (*data.qpos, *data.qvel)
        return obs.copy()


class PointMazeWorld:
    """A PointMaze environment as the harness's world.

    Args:
        name: ``PointMaze_UMaze-v3``, ``PointMaze_Medium-v3``, ``PointMaze_Large-v3`` or
            ``PointMaze_NAME`` for a grid world NAME of ours.
        layout: Its map (``worlds.resolve_layout(name)``); needed for ``PointMaze_NAME``.
        max_steps: The episode's step limit (default: ``step_limit``).
    """

    continuous = True
    slip = 0.0

    def __init__(self, name: str, layout: Layout | None = None, max_steps: int | None = None):
        self.name = name
        self.layout = layout or point_maze_layout(name)
        self.env = make_point_maze_env(self.layout)
        self.max_steps = int(max_steps or step_limit(self.layout))
        self.cells = CellMap.of_env(self.env)
        self.model = self.env.point_env.model
        self.dt = float(self.model.opt.timestep)
        # A push from rest adds the most speed a step can add (the ball's damping only takes
        # speed away), and the speed is clipped to 5 before every step: the i-th step of an episode
        # moves a coordinate at most min(i * gain, 5 + gain) * dt.
        probe = PointMassBatch(self.model, 1)
        probe.reset(self.cells.centre(np.array([0])))
        gain = abs(float(probe.step(np.array([[1.0, 1.0]]))[0, 2]))
        self.max_axis_step = (MAX_SPEED + gain) * self.dt
        farthest = (self.cells.n_cells + self.cells.rows + self.cells.cols) * self.cells.cell_size  # > any need
        horizon = int(np.ceil(farthest / self.max_axis_step + (MAX_SPEED + gain) / max(gain, 1e-9))) + 1
        speeds = np.minimum(gain * np.arange(1, horizon + 1), MAX_SPEED + gain)
        self._reach = np.cumsum(speeds * self.dt)  # the farthest a coordinate gets in 1, 2, ... steps

    # --- the harness's protocol ------------------------------------------------------
    def slips_from(self, rng: np.random.Generator):
        return contextlib.nullcontext()

    def sample_start_goal(self, rng: np.random.Generator, n: int | None = None):
        """Start and goal positions as PointMaze draws them: two different free cells, each
        position uniform within 0.25 cells of its cell's centre."""
        count = 1 if n is None else n
        cells = self.cells.n_cells
        start_cell = rng.integers(cells, size=count)
        goal_cell = (start_cell + 1 + rng.integers(cells - 1, size=count)) % cells if cells > 1 else start_cell
        noise = rng.uniform(-POSITION_NOISE, POSITION_NOISE, size=(2, count, 2)) * self.cells.cell_size
        starts = self.cells.centre(start_cell) + noise[0]
        goals = self.cells.centre(goal_cell) + noise[1]
        return (starts[0], goals[0]) if n is None else (starts, goals)

    def task_keys(self, starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
        """One hashable key per task, for keeping validation draws off the test's."""
        pairs = np.ascontiguousarray(np.concatenate([starts, goals], axis=-1), dtype=np.float64)
        return pairs.view(np.dtype((np.void, pairs.dtype.itemsize * 4))).ravel()

    def reached(self, achieved: np.ndarray, goals: np.ndarray) -> np.ndarray:
        """The environment's own success rule, vectorised."""
        return self.env.compute_reward(achieved, goals, None) > 0

    def steps_lower_bound(self, starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
        """Fewer steps than no episode can take (docs/continuous.md gives the argument): a stretch
        of path shorter than a cell side in the larger coordinate touches only cells that are all
        eight-neighbours of each other, so a path that ends within the success radius of the goal
        (a cell next to the goal's at most) is at least (d - 2) cell sides long in that coordinate,
        d the cells' eight-neighbour distance; so is it at least the larger coordinate's distance
        less the radius; and from rest the ball gains at most one push of speed a step."""
        starts, goals = np.asarray(starts), np.asarray(goals)
        d = self.cells.distances(diagonal=True)[self.cells.cell_of(starts), self.cells.cell_of(goals)]
        straight = np.abs(goals - starts).max(axis=-1) - self.threshold
        around = (d - 2) * self.cells.cell_size
        return self.steps_for_distance(np.maximum(straight, around))

    def steps_for_distance(self, distance):
        """The fewest steps from rest that move a coordinate ``distance`` (at least one)."""
        return np.searchsorted(self._reach, distance).astype(np.int64) + 1

    @cached_property
    def threshold(self) -> float:
        """The success radius, read off the environment's rule by bisection to the last distance
        it accepts (0.45 in PointMaze)."""
        lo, hi = 0.0, 2.0 * self.cells.cell_size  # inside, outside

        def inside(r: float) -> bool:
            return bool(self.reached(np.array([[r, 0.0]]), np.zeros((1, 2)))[0])

        if not inside(lo) or inside(hi):
            raise UsageError(f"{self.name}'s success rule is not a radius around the goal")
        while np.nextafter(lo, hi) < hi:
            mid = (lo + hi) / 2
            if mid in (lo, hi):
                break
            lo, hi = (mid, hi) if inside(mid) else (lo, mid)
        return lo

    def reached_one(self, x: float, y: float, goal: np.ndarray) -> bool:
        """``reached`` for one position: the same Euclidean distance against the same radius."""
        dx, dy = x - goal[0], y - goal[1]
        return math.sqrt(dx * dx + dy * dy) <= self.threshold

    def batch(self, n: int) -> PointMassBatch:
        return PointMassBatch(self.model, n)

    def features_one(self, obs: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """``features`` of one observation and goal, as a (1, 6) row."""
        (cx, cy), (hx, hy) = self.cells.centre_xy, self.cells.half_extent
        row = [(obs[0] - cx) / hx, (obs[1] - cy) / hy, obs[2] / MAX_SPEED, obs[3] / MAX_SPEED]
        return np.array([row + [(goal[0] - cx) / hx, (goal[1] - cy) / hy]], dtype=np.float32)

    def features(self, obs: np.ndarray, goals: np.ndarray) -> np.ndarray:
        """Network inputs: position and goal over the map's half extents, velocity over its limit."""
        half = self.cells.half_extent
        return np.concatenate(
            [
                (obs[..., :2] - self.cells.centre_xy) / half,
                obs[..., 2:] / MAX_SPEED,
                (goals - self.cells.centre_xy) / half,
            ],
            axis=-1,
        ).astype(np.float32)


class StepBound:
    """What the grid oracle is to the grid worlds: here a lower bound on an episode's steps
    (``PointMazeWorld.steps_lower_bound``), not the optimum."""

    def __init__(self, world: PointMazeWorld):
        self.world = world

    def steps(self, starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
        return self.world.steps_lower_bound(starts, goals)
