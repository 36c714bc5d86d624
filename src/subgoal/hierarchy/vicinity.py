"""The vicinity memory ``goal_list`` of RCVL (thesis Algorithm 5, Appendix A.2).

For every goal cell, the set of states from which that cell was reached within
``radius`` low runs. Stored as a boolean matrix (cell id x pose id), so adding a
solution and listing a vicinity are array operations.
"""

from __future__ import annotations

import numpy as np

from subgoal.worlds.core import N_DIRS, World


class VicinityMemory:
    """``goal_list`` indexed by cell, holding pose ids (3-D states)."""

    def __init__(self, world: World):
        self.world = world
        self.members = np.zeros((world.n_cells, world.n_poses), dtype=bool)

    def candidates(self, cell: int) -> np.ndarray:
        """Pose ids in the vicinity of a cell, ascending."""
        return np.flatnonzero(self.members[cell])

    def sizes(self) -> np.ndarray:
        return self.members.sum(axis=1)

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
        self.members[later_cell[keep], earlier[keep]] = True
        if symmetric:
            self.members[earlier_cell[keep], later[keep]] = True

    def state_dict(self) -> dict:
        return {"members": self.members}

    def load_state_dict(self, state: dict) -> None:
        if state["members"].shape != self.members.shape:
            raise ValueError("vicinity memory of another world")
        self.members[...] = state["members"]
