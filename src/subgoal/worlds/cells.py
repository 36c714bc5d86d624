"""A cell abstraction of a continuous 2-D goal space: the thesis's proposed modular discretisation
(§6.2.2) that leaves the environment itself unchanged.

A ``CellMap`` is a 0/1 grid laid over the plane (1 a wall): the cell of any position, the centre
of any cell, the free cells and exact shortest cell paths (breadth-first over the four
neighbours). ``CellMap.of_env`` reads it from an environment that supplies its map: MuJoCo
PointMaze's ``maze`` (``maze_map``, its cell size and centre) or any environment whose unwrapped
form has a ``cell_map()`` returning a ``CellMap``. Nothing here imports MuJoCo: an environment
that is not installed is never touched.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import gymnasium as gym
import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path

from subgoal.errors import UsageError


class CellMap:
    """A grid of square cells over the plane.

    Row 0 is the top row (largest y), column 0 the left column (smallest x), as PointMaze lays its
    ``maze_map`` out; the grid's centre lies at ``centre_xy``.

    Args:
        walls: (rows, cols) booleans, True a wall.
        cell_size: The side of a cell in the plane's units.
        centre_xy: Where the grid's centre lies in the plane.
    """

    def __init__(self, walls: np.ndarray, cell_size: float, centre_xy: Sequence[float] = (0.0, 0.0)):
        walls = np.asarray(walls, dtype=bool)
        if walls.ndim != 2 or walls.size == 0:
            raise UsageError(f"a cell map must be a non-empty 2-D grid, got shape {walls.shape}")
        if cell_size <= 0:
            raise UsageError(f"a cell map's cell size must be positive, got {cell_size}")
        rows, cols = np.nonzero(~walls)
        if len(rows) == 0:
            raise UsageError("the cell map has no free cell: nowhere to start or to go")
        self.walls, self.cell_size = walls, float(cell_size)
        self.rows, self.cols = walls.shape
        self.half_extent = np.array([self.cols, self.rows]) * self.cell_size / 2
        self.centre_xy = np.asarray(centre_xy, dtype=np.float64)
        self.free_rowcol = np.stack([rows, cols], axis=1)
        self.n_cells = len(rows)
        self._id = np.full(walls.shape, -1, dtype=np.int64)
        self._id[rows, cols] = np.arange(self.n_cells)
        self._id_rows: list[list[int]] = self._id.tolist()
        self._distances: np.ndarray | None = None
        self._before: np.ndarray | None = None
        self._diagonal: np.ndarray | None = None

    @classmethod
    def of_env(cls, env: gym.Env) -> CellMap:
        """The cell map an environment supplies, or one line saying why it cannot be had."""
        base = env.unwrapped
        space = getattr(env, "observation_space", None)
        goal = space.spaces.get("desired_goal") if isinstance(space, gym.spaces.Dict) else None
        if goal is None or getattr(goal, "shape", None) != (2,):
            raise UsageError(
                f"{type(base).__name__} has no 2-D goal space (a Dict observation with a 'desired_goal' of "
                "shape (2,)): a cell abstraction needs one"
            )
        if callable(getattr(base, "cell_map", None)):
            return base.cell_map()
        maze = getattr(base, "maze", None)
        if maze is not None and hasattr(maze, "maze_map"):
            walls = np.array([[cell == 1 for cell in row] for row in maze.maze_map], dtype=bool)
            # PointMaze centres its map on the origin: the centre lies at (x_map_center, y_map_center)
            # from the grid's top-left corner
            return cls(walls, maze.maze_size_scaling)
        raise UsageError(
            f"{type(base).__name__} supplies no map: give it a cell_map() method, or use a PointMaze environment"
        )

    # --- positions and cells -----------------------------------------------------
    def cell_of(self, xy: np.ndarray) -> np.ndarray:
        """Cell ids of positions ((..., 2) array); -1 on a wall or outside the grid."""
        xy = np.asarray(xy, dtype=np.float64)
        offset = xy - self.centre_xy + [self.half_extent[0], -self.half_extent[1]]
        col = np.floor(offset[..., 0] / self.cell_size).astype(np.int64)
        row = np.floor(-offset[..., 1] / self.cell_size).astype(np.int64)
        inside = (row >= 0) & (row < self.rows) & (col >= 0) & (col < self.cols)
        ids = np.full(row.shape, -1, dtype=np.int64)
        ids[inside] = self._id[row[inside], col[inside]]
        return ids

    def cell_of_point(self, x: float, y: float) -> int:
        """``cell_of`` for one position, without numpy's per-call cost (an episode's every step)."""
        col = math.floor((x - self.centre_xy[0] + self.half_extent[0]) / self.cell_size)
        row = math.floor(-(y - self.centre_xy[1] - self.half_extent[1]) / self.cell_size)
        if 0 <= row < self.rows and 0 <= col < self.cols:
            return self._id_rows[row][col]
        return -1

    def centre(self, cells: np.ndarray) -> np.ndarray:
        """The centres of cell ids, (..., 2)."""
        rowcol = self.free_rowcol[np.asarray(cells, dtype=np.int64)]
        x = (rowcol[..., 1] + 0.5) * self.cell_size - self.half_extent[0]
        y = self.half_extent[1] - (rowcol[..., 0] + 0.5) * self.cell_size
        return np.stack([x, y], axis=-1) + self.centre_xy

    def cell_at(self, row: int, col: int) -> int:
        """The id of the free cell at (row, col); ValueError on a wall or outside."""
        if not (0 <= row < self.rows and 0 <= col < self.cols) or self._id[row, col] < 0:
            raise ValueError(f"({row}, {col}) is no free cell of this {self.rows}x{self.cols} map")
        return int(self._id[row, col])

    # --- paths -----------------------------------------------------------------------
    def _graph(self, diagonal: bool) -> csr_matrix:
        """Free cells joined to their four (or, ``diagonal``, eight) free neighbours."""
        r, c = self.free_rowcol[:, 0], self.free_rowcol[:, 1]
        moves = ((0, 1), (1, 0), (0, -1), (-1, 0))
        if diagonal:
            moves += ((1, 1), (1, -1), (-1, 1), (-1, -1))
        sources, targets = [], []
        for dr, dc in moves:
            nr, nc = r + dr, c + dc
            inside = (nr >= 0) & (nr < self.rows) & (nc >= 0) & (nc < self.cols)
            neighbour = np.full(len(r), -1)
            neighbour[inside] = self._id[nr[inside], nc[inside]]
            keep = neighbour >= 0
            sources.append(np.flatnonzero(keep))
            targets.append(neighbour[keep])
        s, t = np.concatenate(sources), np.concatenate(targets)
        return csr_matrix((np.ones(len(s)), (s, t)), shape=(self.n_cells, self.n_cells))

    def _searched(self) -> tuple[np.ndarray, np.ndarray]:
        if self._distances is None:
            self._distances, self._before = shortest_path(
                self._graph(diagonal=False), unweighted=True, return_predecessors=True
            )
        return self._distances, self._before

    def distances(self, diagonal: bool = False) -> np.ndarray:
        """(n_cells, n_cells) steps between cells over their four neighbours (``diagonal``: over
        their eight, corners cut; a lower bound for paths in the plane); inf where no path."""
        if not diagonal:
            return self._searched()[0]
        if self._diagonal is None:
            self._diagonal = shortest_path(self._graph(diagonal=True), unweighted=True)
        return self._diagonal

    def diameter(self) -> int:
        """The longest shortest cell path between two connected cells, in moves."""
        distances = self.distances()
        return int(distances[np.isfinite(distances)].max())

    def path(self, start: int, goal: int) -> list[int] | None:
        """The cells of a shortest path from ``start`` to ``goal``, both included; None without one."""
        distances, before = self._searched()
        if not np.isfinite(distances[start, goal]):
            return None
        cells = [goal]
        while cells[-1] != start:
            cells.append(int(before[start, cells[-1]]))
        return cells[::-1]
