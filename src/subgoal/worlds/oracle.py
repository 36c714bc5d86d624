"""Exact shortest paths between poses, and the optimum of the reset distribution.

Distances are breadth-first over the deterministic pose graph (scipy's
compiled BFS), so every later result can be stated relative to the true
optimum rather than to another learner.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path

from subgoal.worlds.core import N_ACTIONS, N_DIRS, World
from subgoal.worlds.limits import ORACLE_CACHE_BYTES


@dataclass(frozen=True)
class OptimumSummary:
    free_cells: int
    poses: int
    mean_steps_pose_goal: float
    mean_steps_position_goal: float
    longest: int


class Oracle:
    """Shortest-path distances of one world, computed lazily per start pose.

    Args:
        world: The world.
        cache_bytes: Distance rows kept for reuse, least recently used dropped first (a row is
            4 bytes a pose); also the size of one batch of breadth-first searches.
    """

    def __init__(self, world: World, cache_bytes: int = ORACLE_CACHE_BYTES):
        self.world = world
        row_bytes = world.n_poses * 4
        self.max_rows = max(1, cache_bytes // row_bytes)
        self._chunk = max(1, min(1024, cache_bytes // (row_bytes * 2 * 3)))  # float64 rows and their reductions
        rows = np.repeat(np.arange(world.n_poses), N_ACTIONS)
        cols = world.next_pose.ravel()
        keep = rows != cols  # bumping a wall is a self-loop: never on a shortest path
        self._graph = csr_matrix((np.ones(keep.sum()), (rows[keep], cols[keep])), shape=(world.n_poses, world.n_poses))
        self._rows: OrderedDict[int, np.ndarray] = OrderedDict()

    def pose_distances(self, starts) -> np.ndarray:
        """(len(starts), n_poses) int32 array: steps from each start pose to every pose."""
        starts = np.atleast_1d(np.asarray(starts, dtype=np.int64))
        rows = {s: self._rows[s] for s in starts.tolist() if s in self._rows}
        for s in rows:
            self._rows.move_to_end(s)
        missing = np.unique([s for s in starts.tolist() if s not in rows])
        for lo in range(0, len(missing), self._chunk):
            chunk = missing[lo : lo + self._chunk]
            dist = shortest_path(self._graph, method="D", unweighted=True, indices=chunk)
            for s, row in zip(chunk.tolist(), dist.astype(np.int32)):
                rows[s] = self._rows[s] = row
                if len(self._rows) > self.max_rows:
                    self._rows.popitem(last=False)
        return np.stack([rows[s] for s in starts.tolist()])

    @property
    def cached_bytes(self) -> int:
        return sum(row.nbytes for row in self._rows.values())

    def goal_distances(self, starts) -> np.ndarray:
        """(len(starts), n_goals) array: steps from each start pose to every goal id (pose or cell,
        by goal mode)."""
        dist = self.pose_distances(starts)
        if self.world.goal_mode == "pose":
            return dist
        return dist.reshape(len(dist), self.world.n_cells, N_DIRS).min(axis=2)

    def steps(self, starts, goals) -> np.ndarray:
        """Optimal steps from each start pose to its goal id (pose or cell, by goal mode)."""
        starts = np.atleast_1d(np.asarray(starts, dtype=np.int64))
        goals = np.atleast_1d(np.asarray(goals, dtype=np.int64))
        return self.goal_distances(starts)[np.arange(len(starts)), goals]

    def summary(self) -> OptimumSummary:
        """Mean optimal episode length under the reset distribution, for both goal modes.

        Start pose uniform over cells and directions; goal cell uniform over the
        other cells; a pose goal's direction uniform over 0..3.
        """
        w = self.world
        total_pose = 0.0
        total_pos = 0.0
        longest = 0
        for lo in range(0, w.n_poses, self._chunk):
            starts = np.arange(lo, min(lo + self._chunk, w.n_poses))
            dist = shortest_path(self._graph, method="D", unweighted=True, indices=starts)
            by_pose = dist.reshape(len(starts), w.n_cells, N_DIRS)
            other = np.arange(w.n_cells)[None, :] != (starts // N_DIRS)[:, None]
            total_pose += by_pose[other].sum()
            total_pos += by_pose.min(axis=2)[other].sum()
            longest = max(longest, int(by_pose[other].max()))
        pairs = w.n_poses * (w.n_cells - 1)
        return OptimumSummary(
            free_cells=w.n_cells,
            poses=w.n_poses,
            mean_steps_pose_goal=total_pose / (pairs * N_DIRS),
            mean_steps_position_goal=total_pos / pairs,
            longest=longest,
        )
