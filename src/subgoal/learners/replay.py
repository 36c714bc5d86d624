"""A bounded numpy ring buffer of named fields with seeded sampling."""

from __future__ import annotations

import numpy as np


class ReplayBuffer:
    """Fixed-capacity FIFO storage of transitions, one numpy array per field.

    Args:
        capacity: Maximum number of transitions; the oldest are overwritten.
        fields: Field name -> numpy dtype (a scalar per transition) or (dtype, shape) (a vector:
            a continuous world's observations, goals and actions).

    Memory is allocated once: ``capacity * sum(itemsize)`` bytes.
    """

    def __init__(self, capacity: int, fields: dict[str, np.dtype | type | tuple]):
        if capacity <= 0:
            raise ValueError(f"buffer capacity must be positive, got {capacity}")
        self.capacity = int(capacity)
        self.data = {
            name: np.zeros((self.capacity, *kind[1]), kind[0])
            if isinstance(kind, tuple)
            else np.zeros(self.capacity, kind)
            for name, kind in fields.items()
        }
        self.size = 0
        self.position = 0  # next slot to write

    def __len__(self) -> int:
        return self.size

    @property
    def nbytes(self) -> int:
        return sum(a.nbytes for a in self.data.values())

    def add(self, **batch: np.ndarray) -> None:
        """Append a batch of transitions (every field an array of the same length)."""
        n = len(next(iter(batch.values())))
        if n == 0:
            return
        if n > self.capacity:  # only the newest fit
            batch = {k: v[-self.capacity :] for k, v in batch.items()}
            n = self.capacity
        idx = (self.position + np.arange(n)) % self.capacity
        for name, array in self.data.items():
            array[idx] = batch[name]
        self.position = (self.position + n) % self.capacity
        self.size = min(self.size + n, self.capacity)

    def sample(self, rng: np.random.Generator, batch_size: int) -> dict[str, np.ndarray]:
        """``batch_size`` transitions drawn uniformly with replacement."""
        if self.size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        idx = rng.integers(self.size, size=batch_size)
        return {name: array[idx] for name, array in self.data.items()}

    # --- checkpointing (numpy arrays and ints only) --------------------------------
    def state_dict(self) -> dict:
        return {
            "size": self.size,
            "position": self.position,
            "data": {name: array[: self.size].copy() for name, array in self.data.items()},
        }

    def load_state_dict(self, state: dict) -> None:
        size = int(state["size"])
        if size > self.capacity or set(state["data"]) != set(self.data):
            raise ValueError("replay buffer state does not fit this buffer")
        for name, array in self.data.items():
            array[:size] = state["data"][name]
        self.size = size
        self.position = int(state["position"])
