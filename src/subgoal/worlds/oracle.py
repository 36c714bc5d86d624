"""Exact shortest paths between poses, and the optimum of the reset distribution.

Distances are breadth-first over the deterministic pose graph (scipy's
compiled BFS), so every later result can be stated relative to the true
optimum rather than to another learner.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path

from subgoal.worlds.core import N_ACTIONS, N_DIRS, World

_CHUNK = 1024


@dataclass(frozen=True)
class OptimumSummary:
    free_cells: int
    poses: int
    mean_steps_pose_goal: float
    mean_steps_position_goal: float
    longest: int


class Oracle:
    """Shortest-path distances of one world, computed lazily per start pose."""

    def __init__(self, world: World):
        self.world = world
        rows = np.repeat(np.arange(world.n_poses), N_ACTIONS)
        cols = world.next_pose.ravel()
        keep = rows != cols  # bumping a wall is a self-loop: never on a shortest path
        self._graph = csr_matrix((np.ones(keep.sum()), (rows[keep], cols[keep])), shape=(world.n_poses, world.n_poses))
        self._rows: dict[int, np.ndarray] = {}

    def pose_distances(self, starts) -> np.ndarray:
        """(len(starts), n_poses) int32 array: steps from each start pose to every pose."""
        starts = np.atleast_1d(np.asarray(starts, dtype=np.int64))
        missing = np.unique([s for s in starts.tolist() if s not in self._rows])
        for lo in range(0, len(missing), _CHUNK):
            chunk = missing[lo : lo + _CHUNK]
            dist = shortest_path(self._graph, method="D", unweighted=True, indices=chunk)
            for s, row in zip(chunk.tolist(), dist.astype(np.int32)):
                self._rows[s] = row
        return np.stack([self._rows[s] for s in starts.tolist()])

    def steps(self, starts, goals) -> np.ndarray:
        """Optimal steps from each start pose to its goal id (pose or cell, by goal mode)."""
        starts = np.atleast_1d(np.asarray(starts, dtype=np.int64))
        goals = np.atleast_1d(np.asarray(goals, dtype=np.int64))
        dist = self.pose_distances(starts)
        if self.world.goal_mode == "pose":
            return dist[np.arange(len(starts)), goals]
        by_cell = dist.reshape(len(starts), self.world.n_cells, N_DIRS).min(axis=2)
        return by_cell[np.arange(len(starts)), goals]

    def summary(self) -> OptimumSummary:
        """Mean optimal episode length under the reset distribution, for both goal modes.

        Start pose uniform over cells and directions; goal cell uniform over the
        other cells; a pose goal's direction uniform over 0..3.
        """
        w = self.world
        total_pose = 0.0
        total_pos = 0.0
        longest = 0
        for lo in range(0, w.n_poses, _CHUNK):
            starts = np.arange(lo, min(lo + _CHUNK, w.n_poses))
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
