"""Monte-Carlo relabelling of an episode's high-level chain (thesis §4.3.3).

For the chain of high-level states s_0 ... s_n (the start, then the end of
every low run that moved) every ordered (state s_a, subgoal s_c, goal s_b) with
a < c <= b is a tuple with reward -(b - a), the number of low runs from s_a to
s_b. Which subgoals count:

- ``"thesis"``: the worked example of §4.3.3 (4 states -> 7 tuples): for a goal
  one run away the subgoal is the goal itself (s_a, s_{a+1}, -1, s_{a+1}); for
  farther goals every strictly intermediate state.
- ``"original"``: the original code, which leaves out the goals one run away.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Literal, get_args

import numpy as np

MCVariant = Literal["thesis", "original"]
MC_VARIANTS: tuple[str, ...] = get_args(MCVariant)


@lru_cache(maxsize=64)
def mc_indices(n_states: int, variant: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Index arrays (state a, subgoal c, goal b) into a chain of ``n_states`` states."""
    if variant not in MC_VARIANTS:
        raise ValueError(f"unknown Monte-Carlo variant {variant!r}; choose one of {', '.join(MC_VARIANTS)}")
    a, c, b = [], [], []
    for gap in range(1, n_states):
        starts = np.arange(n_states - gap)
        if gap == 1:
            if variant == "thesis":
                a.append(starts), c.append(starts + 1), b.append(starts + 1)
            continue
        for k in range(1, gap):
            a.append(starts), c.append(starts + k), b.append(starts + gap)
    if not a:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty, empty
    out = tuple(np.concatenate(x).astype(np.int64) for x in (a, c, b))
    for arr in out:
        arr.setflags(write=False)
    return out


def mc_tuples(chain, variant: str, costs=None, starts=None) -> dict[str, np.ndarray] | None:
    """High-level tuples of one chain: state, action (subgoal), reward, next_state, goal, done.

    The reward is minus the number of low runs from state to goal, or, with ``costs``
    (the cumulative cost at each chain state, e.g. primitive steps), minus the cost between them.
    ``starts[k]``, if given, is where run k began (default ``chain[k]``): the tuple's state.
    """
    chain = np.asarray(chain, dtype=np.int64)
    a, c, b = mc_indices(len(chain), variant)
    if len(a) == 0:
        return None
    state_of = chain if starts is None else np.append(np.asarray(starts, dtype=np.int64), chain[-1])
    if costs is None:
        reward = -(b - a).astype(np.float32)
    else:
        costs = np.asarray(costs, dtype=np.float32)
        reward = -(costs[b] - costs[a])
    return {
        "state": state_of[a],
        "action": chain[c],
        "reward": reward,
        "next_state": chain[a + 1],
        "goal": chain[b],
        "done": np.ones(len(a), dtype=bool),
    }
