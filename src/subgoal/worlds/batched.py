"""N episodes of one world stepped at once with numpy.

Poses and goals are integer ids (see ``subgoal.worlds.core``). Finished
episodes are reset in place, so a caller can step forever with one array of
actions per step. All per-step work is a handful of int32 array operations
with preallocated outputs.
"""

from __future__ import annotations

import numpy as np

from subgoal.worlds.core import N_ACTIONS, World


class BatchedWorld:
    """Steps ``n`` independent episodes of ``world`` in lock-step.

    Args:
        world: The dynamics and reset distribution.
        n: Number of parallel episodes.
        seed: Seed of the batch's own random generator.

    Attributes ``poses`` and ``goals`` hold the episodes now running (those
    reset by the last step already show their new start); ``steps`` gives the
    elapsed steps of each.
    """

    def __init__(self, world: World, n: int, seed: int | None = None):
        if n <= 0:
            raise ValueError(f"a batch needs at least one episode, got n={n}")
        self.world = world
        self.n = n
        self.rng = np.random.default_rng(seed)
        self._next_flat = world.next_pose.astype(np.int32).ravel()
        self._pose_mode = world.goal_mode == "pose"
        self.poses = np.empty(n, dtype=np.int32)
        self.goals = np.empty(n, dtype=np.int32)
        self._t = 0
        # An episode started at step t0 times out when the clock reaches t0 + max_steps.
        self._deadline = np.empty(n, dtype=np.int64)
        self._index = np.empty(n, dtype=np.int32)
        self._cell = np.empty(n, dtype=np.int32)
        self._rewards = np.empty(n, dtype=np.int8)
        self._pool_size = max(1024, 16 * n)
        self._pool_starts = self._pool_goals = np.empty(0, dtype=np.int64)
        self._pool_at = 0
        self.reset()

    @property
    def steps(self) -> np.ndarray:
        return self._t - (self._deadline - self.world.max_steps)

    def reset(self) -> tuple[np.ndarray, np.ndarray]:
        self.poses[:], self.goals[:] = self.world.sample_start_goal(self.rng, self.n)
        self._deadline[:] = self._t + self.world.max_steps
        return self.poses, self.goals

    def _draw(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """k start/goal pairs from a pool drawn in bulk (one generator call per refill)."""
        if self._pool_at + k > len(self._pool_starts):
            size = max(self._pool_size, k)
            self._pool_starts, self._pool_goals = self.world.sample_start_goal(self.rng, size)
            self._pool_at = 0
        lo, self._pool_at = self._pool_at, self._pool_at + k
        return self._pool_starts[lo : self._pool_at], self._pool_goals[lo : self._pool_at]

    def step(self, actions: np.ndarray):
        """Apply one action per episode.

        Returns ``(rewards, terminated, truncated)`` of the step just taken
        (rewards as int8, -1 or 0); episodes that ended are then reset. The
        returned rewards array is reused by the next call.
        """
        np.multiply(self.poses, N_ACTIONS, out=self._index)
        self._index += actions
        np.take(self._next_flat, self._index, out=self.poses)
        if self._pose_mode:
            terminated = self.poses == self.goals
        else:
            np.right_shift(self.poses, 2, out=self._cell)
            terminated = self._cell == self.goals
        self._t += 1
        done = self._deadline <= self._t
        done |= terminated
        truncated = done ^ terminated
        if done.any():
            idx = np.flatnonzero(done)
            self.poses[idx], self.goals[idx] = self._draw(len(idx))
            self._deadline[idx] = self._t + self.world.max_steps
        np.subtract(terminated.view(np.int8), 1, out=self._rewards)
        return self._rewards, terminated, truncated
