"""Steps through the vicinity memory: the agent's own runs as a weighted graph of cells.

An edge u -> v joins two cells where a state p on u is in the vicinity of v (a low run from p
reached v); its weight is the fewest steps the low level expects from any such p to v. Those
legs are one low run long, where the low level's values are accurate; its estimate of a goal
40-80 steps away is off by 9 steps on average (FourRooms-31x31, docs/fidelity.md, "The long leg
of the step tiebreak"). The
shortest weighted path from a cell (Dijkstra, ``scipy.sparse.csgraph``) sums short legs instead
of reading one long one. Built from the memory and the low level as they are, again when either
changes; searches are cached until then.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from subgoal.hierarchy.vicinity import VicinityMemory
from subgoal.worlds.core import N_DIRS

LegSteps = Callable[[np.ndarray, np.ndarray], np.ndarray]  # (poses, goal poses) -> expected steps


class MemoryPaths:
    """Shortest paths over the vicinity memory, legs weighted by ``leg_steps``.

    Args:
        memory: The vicinity memory whose edges are walked.
        leg_steps: The low level's expected steps from poses to goal poses.
        rows_per_chunk: Cells unpacked at a time while listing the edges (memory bound: at
            101x101 a row is 40,000 poses).
    """

    def __init__(self, memory: VicinityMemory, leg_steps: LegSteps, rows_per_chunk: int = 256):
        self.memory, self.leg_steps, self.rows_per_chunk = memory, leg_steps, rows_per_chunk
        self._graph: csr_matrix | None = None
        self._searched: dict[int, np.ndarray] = {}

    def invalidate(self) -> None:
        """Forget the graph: the memory or the low level changed."""
        self._graph, self._searched = None, {}

    def steps_from(self, cell: int) -> np.ndarray:
        """For every cell, the fewest steps the memory's legs add up to from ``cell``; inf where
        the memory does not lead."""
        if cell not in self._searched:
            if len(self._searched) >= 64:  # 8 bytes a cell a search: keep the cache small
                self._searched.clear()
            self._searched[cell] = dijkstra(self.graph(), directed=True, indices=cell)
        return self._searched[cell]

    def graph(self) -> csr_matrix:
        if self._graph is None:
            self._graph = self._build()
        return self._graph

    def _build(self) -> csr_matrix:
        n_cells = self.memory.world.n_cells
        sources, targets = [], []
        for first in range(0, n_cells, self.rows_per_chunk):
            rows = self.memory.bits[first : first + self.rows_per_chunk]
            member = np.unpackbits(rows, axis=1, count=self.memory.n_poses, bitorder="little")
            cell, pose = np.nonzero(member)
            sources.append(pose)
            targets.append(cell + first)
        poses, cells = np.concatenate(sources).astype(np.int64), np.concatenate(targets).astype(np.int64)
        if len(poses) == 0:
            return csr_matrix((n_cells, n_cells))
        # a subgoal counts as reached on its cell: the leg to a cell is the best of its poses
        goals = cells[:, None] * N_DIRS + np.arange(N_DIRS)
        legs = self.leg_steps(np.repeat(poses, N_DIRS), goals.ravel()).reshape(-1, N_DIRS).min(axis=1)
        legs = np.maximum(legs, 1.0)  # one step at least: a wrong estimate must not make a leg free
        edge = poses // N_DIRS * n_cells + cells
        order = np.argsort(edge, kind="stable")
        edge, legs = edge[order], legs[order]
        first_of = np.flatnonzero(np.r_[True, edge[1:] != edge[:-1]])
        weights = np.minimum.reduceat(legs, first_of)
        edge = edge[first_of]
        return csr_matrix((weights, (edge // n_cells, edge % n_cells)), shape=(n_cells, n_cells))
