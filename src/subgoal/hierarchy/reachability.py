"""``is_reachable`` (thesis §4.3.2): every ordered pair of states seen within one low run.

Stored as a bit matrix over (pose id, goal id): constant-time lookup, and
n_poses * n_goals / 8 bytes (101 KB at FourRooms 15x15 pose goals, 12.5 MB at
FourRooms 51x51), however many runs were recorded.
"""

from __future__ import annotations

import functools

import numpy as np

from subgoal.worlds.core import World


class ReachabilityIndex:
    """Pairs (s, g) such that some low run visited s and then a pose achieving g."""

    def __init__(self, world: World):
        self.world = world
        self.n_goals = world.n_goals
        self.bits = np.zeros((world.n_poses, (self.n_goals + 7) // 8), dtype=np.uint8)

    @property
    def nbytes(self) -> int:
        return self.bits.nbytes

    def __len__(self) -> int:
        return int(np.unpackbits(self.bits, axis=1, count=self.n_goals, bitorder="little").sum())

    def contains(self, state: int, goal: int) -> bool:
        return bool(self.bits[state, goal >> 3] >> (goal & 7) & 1)

    def add_run(self, poses) -> None:
        """Record every ordered pair (poses[i], goal of poses[j]), i < j, of one run."""
        poses = np.asarray(poses, dtype=np.int64)
        if len(poses) < 2:
            return
        i, j = _pairs(len(poses))
        s = poses[i]
        g = self.world.goal_of_pose(poses[j])
        keep = self.world.goal_of_pose(s) != g  # a state trivially reaches itself
        s, g = s[keep], g[keep]
        np.bitwise_or.at(self.bits, (s, g >> 3), (1 << (g & 7)).astype(np.uint8))

    def state_dict(self) -> dict:
        return {"bits": self.bits}

    def load_state_dict(self, state: dict) -> None:
        if state["bits"].shape != self.bits.shape:
            raise ValueError("reachability index of another world")
        self.bits[...] = state["bits"]


@functools.lru_cache(maxsize=64)
def _pairs(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Every index pair i < j of n (runs are a few poses long: the same few lengths recur)."""
    i, j = np.triu_indices(n, k=1)
    i.flags.writeable = j.flags.writeable = False
    return i, j
