"""What one two-level episode produces and what its decisions share."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class HighChain:
    """High-level states visited in sequence and the cumulative primitive steps at each.

    ``starts`` (one per run), when given, are the states the runs began from, for chains whose
    runs do not join end to start (RCRL's repositioning); by default run k starts at state k.
    """

    states: list[int]
    costs: list[int]
    starts: list[int] | None = None


@dataclass
class EpisodeRecord:
    """What one hierarchical episode did, for learning and for the logs."""

    success: bool
    failure: str
    steps: int
    proposals: int
    low_runs: int
    low_successes: int
    solution: list[int]  # start, then the end of every low run (Alg. 4 l. 30)
    chains: list[HighChain]  # the high-level steps to relabel (Algorithm 4: one chain per episode)
    low_states: list[int]
    low_actions: list[int]
    low_next: list[int]
    low_goals: list[int]
    penalties: list[tuple[int, int, int]]  # (state, subgoal, target) of illegal proposals
    frames: list[tuple[int, list[int]]] | None = None
    low_pieces: list[int] | None = None  # where continuous pieces of low transitions begin (RCRL)
    low_trajectories: list | None = None  # a continuous world's low runs (``continuous_low.Trajectory``)


@dataclass
class EpisodeContext:
    """What the decisions of one episode share, read and written by the episode runner and the proposer.

    Attributes:
        train: A training episode (sampled proposals, exploration) or a greedy one.
        stack: The goal stack, deepest entry last (empty for runners without one).
        test_rng: At test, the evaluation's own random stream (LRGP's noisy re-proposals).
        avoid: (state, cell) pairs a greedy run from that state failed to move towards (``retry_stuck``,
            ``retry_loops``).
        refused: The last proposal was refused: perturb the next one (test only).
    """

    train: bool
    stack: list[int] = field(default_factory=list)
    test_rng: np.random.Generator | None = None
    avoid: set[tuple[int, int]] = field(default_factory=set)
    refused: bool = False

    def mark_unreachable(self, state: int, cell: int) -> None:
        """A greedy run from ``state`` failed towards ``cell``: aim there from it no more, propose afresh."""
        self.avoid.add((state, cell))
        self.refused = True
