"""The fast core under every world: poses as integer ids and a transition table.

A pose is (x, y, dir) on a free cell. Its id is ``cell * 4 + dir`` where
``cell`` indexes the layout's free cells in row-major order. A goal is either
a pose id (``pose`` mode, the thesis's 3-D goals) or a cell id (``position``
mode, the original environment and LRGP). Every algorithm in the library works
on these ids; coordinates appear only at the edges (observations, pictures).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Literal

import numpy as np

from subgoal.worlds.layout import Layout

GoalMode = Literal["pose", "position"]
GOAL_MODES: tuple[str, ...] = ("pose", "position")

N_DIRS = 4
N_ACTIONS = 3
TURN_LEFT, TURN_RIGHT, FORWARD = 0, 1, 2
# dir 0..3 = right, down, left, up (y grows downwards).
DIR_DX = np.array([1, 0, -1, 0])
DIR_DY = np.array([0, 1, 0, -1])


class World:
    """Pose space and deterministic dynamics of a layout.

    Attributes:
        layout: The grid.
        goal_mode: ``"pose"`` or ``"position"``.
        cells: (n_cells, 2) int array of free cells as (x, y).
        pose_xyd: (n_poses, 3) int array, the (x, y, dir) of every pose id.
        next_pose: (n_poses, 3) int array, the pose after each action.
        max_steps: Truncation limit of an episode, ``layout.step_limit`` unless given.
        slip: The probability that an action is replaced by one drawn uniformly from all three
            (a slippery world, as HRAC's maze with 0.25); 0 for the deterministic world. The
            transition table stays the deterministic part, and so does the oracle.
        slip_rng: The stream slips are drawn from: the algorithm's own while it trains, the
            evaluation's during a test (``slips_from``).
    """

    def __init__(self, layout: Layout, goal_mode: GoalMode = "pose", max_steps: int | None = None, slip: float = 0.0):
        if goal_mode not in GOAL_MODES:
            raise ValueError(f"unknown goal mode {goal_mode!r}; choose one of {', '.join(GOAL_MODES)}")
        if not 0.0 <= slip < 1.0:
            raise ValueError(f"slip must lie in [0, 1), got {slip}")
        self.slip = float(slip)
        self.slip_rng: np.random.Generator | None = None
        self.layout = layout
        self.goal_mode: GoalMode = goal_mode
        self.max_steps = int(max_steps) if max_steps is not None else layout.step_limit
        if self.max_steps <= 0:
            raise ValueError(f"max_steps must be positive, got {self.max_steps}")

        ys, xs = np.nonzero(~layout.walls)
        self.cells = np.stack([xs, ys], axis=1).astype(np.int64)
        self.n_cells = len(self.cells)
        if self.n_cells < 2:
            raise ValueError(f"layout {layout.name!r} needs at least two free cells (a start and a goal)")
        self.n_poses = self.n_cells * N_DIRS
        self.cell_id = np.full((layout.height, layout.width), -1, dtype=np.int64)
        self.cell_id[ys, xs] = np.arange(self.n_cells)

        cell = np.repeat(np.arange(self.n_cells), N_DIRS)
        direction = np.tile(np.arange(N_DIRS), self.n_cells)
        self.pose_xyd = np.column_stack([self.cells[cell], direction])
        self.pose_xyd.setflags(write=False)

        nx = self.pose_xyd[:, 0] + DIR_DX[direction]
        ny = self.pose_xyd[:, 1] + DIR_DY[direction]
        inside = (nx >= 0) & (nx < layout.width) & (ny >= 0) & (ny < layout.height)
        target = np.full(self.n_poses, -1)
        target[inside] = self.cell_id[ny[inside], nx[inside]]
        blocked = target < 0
        forward = np.where(blocked, cell, target) * N_DIRS + direction
        self.next_pose = np.column_stack(
            [cell * N_DIRS + (direction - 1) % N_DIRS, cell * N_DIRS + (direction + 1) % N_DIRS, forward]
        )
        self.next_pose.setflags(write=False)

    # --- slips ---------------------------------------------------------------
    def slipped(self, action: int) -> int:
        """The action the world carries out for ``action``: itself, or with probability ``slip`` one
        drawn uniformly (call only when ``slip`` is set)."""
        rng = self.slip_rng
        if rng.random() < self.slip:
            return int(rng.integers(N_ACTIONS))
        return action

    def slipped_all(self, actions: np.ndarray) -> np.ndarray:
        """``slipped`` for a batch of actions; the actions themselves in a deterministic world."""
        if not self.slip:
            return actions
        rng = self.slip_rng
        slips = rng.random(len(actions)) < self.slip
        return np.where(slips, rng.integers(N_ACTIONS, size=len(actions)), actions)

    @contextmanager
    def slips_from(self, rng: np.random.Generator) -> Iterator[None]:
        """Draw slips from ``rng`` inside the block (a test's own stream), then from the stream before."""
        before, self.slip_rng = self.slip_rng, rng
        try:
            yield
        finally:
            self.slip_rng = before

    # --- goals -------------------------------------------------------------
    @property
    def n_tasks(self) -> int:
        """How many (start pose, goal) tasks the reset distribution has: every pose, every goal off
        its cell."""
        return self.n_poses * (self.n_cells - 1) * (self.n_goals // self.n_cells)

    def task_keys(self, starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
        """One key per (start pose, goal id) task, for keeping validation draws off the test's."""
        return np.asarray(starts, dtype=np.int64) * self.n_goals + np.asarray(goals, dtype=np.int64)

    @property
    def n_goals(self) -> int:
        return self.n_poses if self.goal_mode == "pose" else self.n_cells

    @property
    def goal_dim(self) -> int:
        return 3 if self.goal_mode == "pose" else 2

    def goal_of_pose(self, poses):
        """The goal id a pose achieves (itself, or its cell)."""
        return poses if self.goal_mode == "pose" else poses // N_DIRS

    def goal_xy(self, goals) -> np.ndarray:
        """Goal ids to (x, y[, dir]) coordinates."""
        goals = np.asarray(goals)
        if self.goal_mode == "pose":
            return self.pose_xyd[goals]
        return self.cells[goals]

    def goal_cell(self, goals):
        return goals // N_DIRS if self.goal_mode == "pose" else goals

    # --- conversions ---------------------------------------------------------
    def pose_id(self, x: int, y: int, direction: int) -> int:
        """The id of pose (x, y, dir); ValueError on a wall or outside the grid."""
        return int(self.cell_index(x, y) * N_DIRS + self._check_dir(direction))

    def cell_index(self, x: int, y: int) -> int:
        x, y = int(x), int(y)
        if not (0 <= x < self.layout.width and 0 <= y < self.layout.height):
            raise ValueError(
                f"({x},{y}) is outside the {self.layout.width}x{self.layout.height} grid of {self.layout.name}"
            )
        cid = int(self.cell_id[y, x])
        if cid < 0:
            raise ValueError(f"({x},{y}) is a wall in {self.layout.name}")
        return cid

    def goal_id(self, goal) -> int:
        """Coordinates of a goal (x, y, dir) or (x, y), checked, to a goal id."""
        coords = _as_coords(goal, "goal")
        if self.goal_mode == "pose":
            if len(coords) != 3:
                raise ValueError(f"a pose goal needs (x, y, dir), got {len(coords)} values")
            return self.pose_id(*coords)
        if len(coords) != 2:
            raise ValueError(f"a position goal needs (x, y), got {len(coords)} values")
        return self.cell_index(*coords)

    def pose_of(self, pose) -> int:
        """Coordinates (x, y, dir), checked, to a pose id."""
        coords = _as_coords(pose, "pose")
        if len(coords) != 3:
            raise ValueError(f"a pose needs (x, y, dir), got {len(coords)} values")
        return self.pose_id(*coords)

    @staticmethod
    def _check_dir(direction: int) -> int:
        direction = int(direction)
        if not 0 <= direction < N_DIRS:
            raise ValueError(f"direction must be 0..3 (right, down, left, up), got {direction}")
        return direction

    # --- the reset distribution -------------------------------------------
    def sample_start_goal(self, rng: np.random.Generator, n: int | None = None):
        """Start pose uniform (cell and dir), goal cell uniform among the other cells.

        In pose mode the goal direction is uniform over 0..3 (the original drew
        0..2 only; see docs/fidelity.md). Returns ids; arrays when ``n`` is given.
        """
        size = 1 if n is None else n
        start_cell = rng.integers(self.n_cells, size=size)
        start_dir = rng.integers(N_DIRS, size=size)
        goal_cell = rng.integers(self.n_cells - 1, size=size)
        goal_cell += goal_cell >= start_cell
        start = start_cell * N_DIRS + start_dir
        if self.goal_mode == "pose":
            goal = goal_cell * N_DIRS + rng.integers(N_DIRS, size=size)
        else:
            goal = goal_cell
        if n is None:
            return int(start[0]), int(goal[0])
        return start, goal


def _as_coords(value, what: str) -> tuple[int, ...]:
    arr = np.asarray(value)
    if arr.ndim != 1 or not np.issubdtype(arr.dtype, np.integer) and not _integral(arr):
        raise ValueError(f"a {what} must be a flat sequence of integers, got {value!r}")
    return tuple(int(v) for v in arr)


def _integral(arr: np.ndarray) -> bool:
    return np.issubdtype(arr.dtype, np.floating) and bool(np.all(arr == np.round(arr)))
