"""A goal-conditioned Q-table: the learner of the tabular hierarchies (HierQ).

Values live in one float32 array ``Q[state, goal, action]``, started at ``low`` (a pair never
tried looks as bad as the bound, so a greedy agent keeps to what it has seen reach). Updates are
one-step Q-learning over minibatches from the table's replay; targets are computed before any
entry of the minibatch changes and are clipped to ``[low, 0]``, the range of a return of at most
``-low`` steps costing -1 each (Levy et al.'s bound on a level's values, here its attempts).
"""

from __future__ import annotations

import numpy as np

from subgoal.learners.replay import ReplayBuffer

TRANSITION_FIELDS = {
    "state": np.int32,
    "goal": np.int32,
    "action": np.int32,
    "reward": np.float32,
    "next_state": np.int32,
    "done": np.float32,
}


class GoalQTable:
    """``Q[state, goal, action]`` with batched Q-learning updates.

    Args:
        n_states: States (pose or cell ids).
        n_goals: Goals (cell ids).
        n_actions: Actions (primitive actions, or cells for a subgoal level).
        alpha: Learning rate.
        gamma: Discount.
        low: The lowest value a target may take (minus the level's horizon), and the initial value.
        buffer_size: Replay capacity.
    """

    def __init__(
        self, n_states: int, n_goals: int, n_actions: int, alpha: float, gamma: float, low: float, buffer_size: int
    ):
        self.q = np.full((n_states, n_goals, n_actions), low, dtype=np.float32)
        self.alpha, self.gamma, self.low = alpha, gamma, low
        self.buffer = ReplayBuffer(buffer_size, TRANSITION_FIELDS)
        self.updates = 0

    @staticmethod
    def bytes_for(n_states: int, n_goals: int, n_actions: int) -> int:
        return n_states * n_goals * n_actions * 4

    def greedy(self, state: int, goal: int) -> int:
        """The best action; ties go to the lowest id."""
        return int(np.argmax(self.q[state, goal]))

    def store(self, state, goal, action, reward, next_state, done) -> None:
        self.buffer.add(state=state, goal=goal, action=action, reward=reward, next_state=next_state, done=done)

    def update(self, rng: np.random.Generator, batches: int, batch_size: int) -> None:
        """``batches`` Q-learning steps, each on a minibatch drawn from the replay."""
        if len(self.buffer) == 0:
            return
        for _ in range(batches):
            b = self.buffer.sample(rng, batch_size)
            s, g, a = b["state"], b["goal"], b["action"]
            best_next = self.q[b["next_state"], g].max(axis=-1)
            target = np.clip(b["reward"] + self.gamma * (1.0 - b["done"]) * best_next, self.low, 0.0)
            current = self.q[s, g, a]
            self.q[s, g, a] = current + self.alpha * (target - current)
        self.updates += batches

    def state_dict(self) -> dict:
        return {"q": self.q, "updates": self.updates, "buffer": self.buffer.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        if state["q"].shape != self.q.shape:
            raise ValueError(f"a Q-table of shape {state['q'].shape} does not fit this world's {self.q.shape}")
        self.q = np.array(state["q"], dtype=np.float32)
        self.updates = int(state["updates"])
        self.buffer.load_state_dict(state["buffer"])
