"""The vicinity memory ``goal_list`` of RCVL (thesis Algorithm 5, Appendix A.2).

For every goal cell, the set of states from which that cell was reached within
``radius`` low runs. Stored as a bit matrix (cell id x pose id, 8 poses a byte), so
adding a solution and listing a vicinity are array operations: 10 KB at FourRooms
15x15, 50 MB at FourRooms 101x101 (400 MB as one byte a pair).

The same memory read as a graph of cells (an edge u -> v where a state on u is in the vicinity
of v; a cell x cell bit matrix beside it, 12.5 MB at 101x101) gives the fewest vicinity steps the
agent's own experience knows from one cell to every other, by breadth-first search.
"""

from __future__ import annotations

import numpy as np

from subgoal.worlds.core import N_DIRS, World

# What the searches since the last add may hold: every cell's of a 51x51 world (10 MB), 800 of a
# 101x101 world's 10,000 (a greedy episode proposes from a few hundred cells, a test from most).
SEARCH_CACHE_BYTES = 32 * 2**20


class VicinityMemory:
    """``goal_list`` indexed by cell, holding pose ids (3-D states)."""

    def __init__(self, world: World):
        self.world = world
        self.n_poses = world.n_poses
        self.bits = np.zeros((world.n_cells, (world.n_poses + 7) // 8), dtype=np.uint8)
        self.links = np.zeros((world.n_cells, (world.n_cells + 7) // 8), dtype=np.uint8)
        self._searched: dict[int, np.ndarray] = {}  # breadth-first searches since the last add, bounded
        self.revision = 0  # bumped by every add; what is derived from the memory keys on it

    def add(self, cells, poses) -> None:
        """Pose ``poses[i]`` joins the vicinity of cell ``cells[i]``."""
        cells, poses = np.asarray(cells, dtype=np.int64), np.asarray(poses, dtype=np.int64)
        np.bitwise_or.at(self.bits, (cells, poses >> 3), (1 << (poses & 7)).astype(np.uint8))
        self._link(poses // N_DIRS, cells)

    def _link(self, from_cells: np.ndarray, to_cells: np.ndarray) -> None:
        np.bitwise_or.at(self.links, (from_cells, to_cells >> 3), (1 << (to_cells & 7)).astype(np.uint8))
        self._searched.clear()
        self.revision += 1

    def steps_from(self, cell: int) -> np.ndarray:
        """For every cell, the fewest vicinity steps (a state in the vicinity of the next cell) by which
        the memory leads from ``cell`` to it: 0 for ``cell`` itself, -1 where it does not lead."""
        if cell in self._searched:
            return self._searched[cell]
        n = self.world.n_cells
        steps = np.full(n, -1, dtype=np.int32)
        steps[cell] = 0
        frontier, depth = np.array([cell]), 0
        while len(frontier):
            depth += 1
            reached = np.unpackbits(np.bitwise_or.reduce(self.links[frontier], axis=0), count=n, bitorder="little")
            frontier = np.flatnonzero(reached.astype(bool) & (steps < 0))
            steps[frontier] = depth
        if len(self._searched) * steps.nbytes >= SEARCH_CACHE_BYTES:
            self._searched.clear()
        self._searched[cell] = steps
        return steps

    def candidates(self, cell: int) -> np.ndarray:
        """Pose ids in the vicinity of a cell, ascending."""
        return np.flatnonzero(np.unpackbits(self.bits[cell], count=self.n_poses, bitorder="little"))

    def sizes(self) -> np.ndarray:
        return np.bitwise_count(self.bits).sum(axis=1, dtype=np.int64)

    def mean_size(self) -> float:
        """Mean vicinity size over the non-empty cells (0 when all are empty)."""
        sizes = self.sizes()
        return float(sizes[sizes > 0].mean()) if sizes.any() else 0.0

    def add_solution(self, solution, radius: int, symmetric: bool) -> None:
        """Algorithm 5: state ``solution[t-j]`` (j = 1..radius runs earlier) joins the vicinity of
        the cell of ``solution[t]``; with ``symmetric`` also the reverse. Pairs on the same cell
        are skipped, as the original."""
        poses = np.asarray(solution, dtype=np.int64)
        if len(poses) < 2 or radius <= 0:
            return
        later, earlier = [], []
        for j in range(1, min(radius, len(poses) - 1) + 1):
            later.append(poses[j:])
            earlier.append(poses[:-j])
        later, earlier = np.concatenate(later), np.concatenate(earlier)
        later_cell, earlier_cell = later // N_DIRS, earlier // N_DIRS
        keep = later_cell != earlier_cell
        self.add(later_cell[keep], earlier[keep])
        if symmetric:
            self.add(earlier_cell[keep], later[keep])

    def state_dict(self) -> dict:
        return {"bits": self.bits}

    def load_state_dict(self, state: dict) -> None:
        # checkpoints of the earlier layout hold one byte a pair ("members")
        bits = state["bits"] if "bits" in state else np.packbits(state["members"], axis=1, bitorder="little")
        if bits.shape != self.bits.shape:
            raise ValueError("vicinity memory of another world")
        self.bits[...] = bits
        self.links[...] = 0
        for cell in range(self.world.n_cells):  # row by row: never the whole pose matrix unpacked
            sources = np.unique(self.candidates(cell) // N_DIRS)
            self._link(sources, np.full(len(sources), cell))
