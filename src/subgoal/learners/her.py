"""Hindsight experience relabelling ('future' strategy), vectorised over an episode."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MAX_RELABELS = 100  # the HER paper used k = 4 or 8; beyond a hundred the copies only repeat goals


@dataclass
class HERConfig:
    """Hindsight relabelling of low-level / flat transitions (thesis §3.2, §4.3.1).

    Attributes:
        relabels: Relabelled copies per transition (k); 0 disables HER.
        include_self: Whether a transition's own next state may be its new goal
            ('future' inclusive, as the original and Stable-Baselines3).
        terminal_on_success: Mark a relabelled transition that reaches its new
            goal as terminal. The original code kept the old flag (a bug: the
            success then bootstraps); see docs/fidelity.md.
        window: Ours: draw the new goal among the next ``window`` transitions only
            (0: anywhere later in the trajectory, the thesis and the original). A
            low level that walks a few steps a run learns mostly from goals far
            beyond its reach otherwise.
    """

    relabels: int = 1
    include_self: bool = True
    terminal_on_success: bool = True
    window: int = 0

    def validate(self) -> None:
        if not 0 <= self.relabels <= MAX_RELABELS:
            raise ValueError(
                f"her.relabels must be from 0 to {MAX_RELABELS} (each copies every transition), got {self.relabels}"
            )
        if self.window < 0:
            raise ValueError(f"her.window must be >= 0 (0: the whole trajectory), got {self.window}")


def future_indices(T: int, cfg: HERConfig, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray] | None:
    """For a trajectory of ``T`` transitions: which transition each relabelled copy is of, and
    the later transition whose achieved goal becomes its goal; None when there is none."""
    if cfg.relabels == 0 or T == 0:
        return None
    index = np.repeat(np.arange(T), cfg.relabels)
    lo = index if cfg.include_self else index + 1
    keep = lo < T
    index, lo = index[keep], lo[keep]
    if len(index) == 0:
        return None
    end = T if cfg.window == 0 else np.minimum(T, lo + cfg.window)
    return index, lo + (rng.random(len(index)) * (end - lo)).astype(np.int64)


def future_relabel(
    next_goal: np.ndarray, done: np.ndarray, cfg: HERConfig, rng: np.random.Generator
) -> dict[str, np.ndarray] | None:
    """Relabelled copies of one trajectory's transitions.

    Args:
        next_goal: (T,) the goal id achieved by each transition's next state.
        done: (T,) the transitions' stored terminal flags.
        cfg: The relabelling options.
        rng: Source of the future indices.

    Returns:
        ``index`` (which transition each copy relabels), ``goal``, ``reward``
        (0 if the copy reaches its new goal, else -1) and ``done``; or None
        when there is nothing to relabel.
    """
    picked = future_indices(len(next_goal), cfg, rng)
    if picked is None:
        return None
    index, future = picked
    goal = next_goal[future]
    achieved = next_goal[index] == goal
    reward = achieved.astype(np.float32) - 1.0
    new_done = achieved if cfg.terminal_on_success else done[index]
    return {"index": index, "goal": goal, "reward": reward, "done": new_done.astype(bool)}
