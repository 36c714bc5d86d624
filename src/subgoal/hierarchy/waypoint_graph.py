"""Search on the replay buffer's graph (SoRB: Eysenbach, Salakhutdinov and Levine, NeurIPS 2019).

Nodes are states; the weight of the edge i -> j is the steps a goal-conditioned low level expects
from state i to node j's goal, and edges longer than ``max_dist`` are cut, because a value
function is trusted only over short distances. All shortest paths between nodes are computed once
per graph (Dijkstra, ``scipy.sparse.csgraph``); an episode's plan then adds its own two ends: the
legs from its state to every node and from every node to its goal, each also cut at ``max_dist``,
and the direct leg when it is no longer than the path through the graph.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path


class WaypointGraph:
    """All shortest paths over nodes whose pairwise leg lengths are given.

    Args:
        legs: (n, n) estimated steps from node i to node j (the diagonal is ignored).
        max_dist: Longer legs are no edges.
    """

    def __init__(self, legs: np.ndarray, max_dist: float):
        n = len(legs)
        if legs.shape != (n, n):
            raise ValueError(f"legs must be a square matrix, got shape {legs.shape}")
        self.n, self.max_dist = n, float(max_dist)
        keep = (legs <= max_dist) & ~np.eye(n, dtype=bool)
        rows, cols = np.nonzero(keep)
        # a leg estimated at zero or less must still cost something, or Dijkstra sees no edge at all
        weights = np.maximum(legs[rows, cols], 1e-3)
        graph = csr_matrix((weights, (rows, cols)), shape=(n, n))
        self.edges = len(rows)
        self.distances, self._before = shortest_path(graph, method="D", directed=True, return_predecessors=True)

    def plan(self, to_nodes: np.ndarray, from_nodes: np.ndarray, direct: float) -> tuple[list[int], float]:
        """The node indices to visit in order (empty: go straight to the goal) and the plan's length.

        Args:
            to_nodes: (n,) estimated steps from the state to every node.
            from_nodes: (n,) estimated steps from every node to the goal.
            direct: Estimated steps from the state to the goal.
        """
        direct = float(direct) if direct <= self.max_dist else np.inf
        if self.n == 0:
            return [], direct
        entry = np.where(to_nodes <= self.max_dist, to_nodes, np.inf)
        leave = np.where(from_nodes <= self.max_dist, from_nodes, np.inf)
        through = self.distances + leave[None, :]  # (n, n): from node i via j to the goal
        best_exit = through.argmin(axis=1)
        total = entry + through[np.arange(self.n), best_exit]
        first = int(total.argmin())
        if not np.isfinite(total[first]) or total[first] >= direct:
            return [], direct
        return self._path(first, int(best_exit[first])), float(total[first])

    def _path(self, first: int, last: int) -> list[int]:
        path = [last]
        while path[-1] != first:
            path.append(int(self._before[first, path[-1]]))
        return path[::-1]
