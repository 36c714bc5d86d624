"""What every algorithm offers the training harness.

An algorithm owns its learners and random streams; the harness owns the
protocol (when to evaluate, what to log, checkpoints). They meet here.
"""

from __future__ import annotations

import copy
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
import torch

from subgoal.worlds.core import World

# Failure reasons of a test episode (thesis §5.1 and docs/reference/original-code.md).
SUCCESS = ""
TIMEOUT = "timeout"  # the world's step limit (120 at 15x15)
PROPOSALS = "proposals"  # more than H_h subgoal proposals
STUCK = "stuck"  # a low run ended where it started
FAILURES = (TIMEOUT, PROPOSALS, STUCK)


@dataclass
class EpisodeStats:
    """What one training episode did."""

    success: bool
    steps: int
    extra: dict[str, float] = field(default_factory=dict)


@dataclass
class TestResults:
    """Greedy test episodes, one entry each.

    Attributes:
        steps: Primitive steps taken.
        success: Whether the goal was reached.
        failure: A reason from ``FAILURES`` for each failed episode, "" otherwise.
        subgoals: Subgoals proposed per episode (hierarchies only).
        low_runs: Low runs started, summed over the episodes (hierarchies only).
        low_successes: Low runs that reached their target (hierarchies only).
        extra: Figures of the algorithm's own for the whole test (SoRB's graph size and planning time).
    """

    steps: np.ndarray
    success: np.ndarray
    failure: np.ndarray
    subgoals: np.ndarray | None = None
    low_runs: int = 0
    low_successes: int = 0
    extra: dict[str, float] = field(default_factory=dict)


@dataclass
class Trace:
    """One episode for pictures: the pose after every step and the subgoal stack then."""

    goal: int
    poses: list[int]
    stacks: list[list[int]]
    success: bool
    solution: list[int] | None = None  # hierarchies: the high-level states (start, end of every low run)
    positions: np.ndarray | None = None  # continuous worlds: (T + 1, 2) positions; ``poses`` are their cells
    goal_position: np.ndarray | None = None  # continuous worlds: the goal's position; ``goal`` is its cell


class Algorithm(ABC):
    """A trainable agent for one world.

    Subclasses define ``name``, take ``(world, cfg, seed)`` and keep every
    random stream they use in ``self.rngs`` so that checkpoints capture them.
    """

    name: ClassVar[str]
    hierarchical: ClassVar[bool] = False
    # The kinds of world it runs on: "grid" (worlds/core.py), "continuous" (worlds/point_maze.py).
    kinds: ClassVar[tuple[str, ...]] = ("grid",)
    # Whether some learner's updates can overlap the others' in a second process (the hierarchies').
    update_process: ClassVar[bool] = False
    # Bumped whenever the layout of ``state_dict`` changes; checkpoints of another layout are refused.
    state_version: ClassVar[int] = 1

    def __init__(self, world: World, cfg: Any, seed: int):
        self.world = world
        self.cfg = cfg
        streams = np.random.SeedSequence(seed).spawn(5)
        self.rngs: dict[str, np.random.Generator] = {
            name: np.random.default_rng(s) for name, s in zip(("episodes", "explore", "replay", "high"), streams)
        }
        if world.slip:  # a stream of its own, so that a deterministic world's streams stay as they are
            self.rngs["slip"] = world.slip_rng = np.random.default_rng(streams[4])
        torch.manual_seed(seed)

    @abstractmethod
    def train_episode(self, episode: int) -> EpisodeStats:
        """Run training episode ``episode`` (0-based) and learn from it."""

    @abstractmethod
    def test(self, starts: np.ndarray, goals: np.ndarray, rng: np.random.Generator) -> TestResults:
        """Greedy episodes from the given start poses to the given goal ids; no learning.

        ``rng`` is the evaluation's own stream, for any randomness a test needs (LRGP's noisy
        re-proposals): a test never draws from the training streams."""

    @abstractmethod
    def trace(self, start: int, goal: int, rng: np.random.Generator) -> Trace:
        """One greedy episode recorded step by step."""

    @classmethod
    def sized_defaults(cls, k: float) -> dict[str, Any]:
        """The algorithm's own defaults for a world whose longest path is ``k`` (> 1) times
        FourRooms-15x15's, as dotted keys (the size rule's shared keys are in experiments/sizing.py)."""
        return {}

    @classmethod
    def continuous_defaults(cls) -> dict[str, Any]:
        """The algorithm's own defaults on a continuous world, as dotted keys."""
        return {}

    def exploration(self, episode: int) -> float:
        """The exploration rate of an episode, for the logs."""
        return float("nan")

    def start_update_process(self, threads: int) -> None:
        """Run learner updates that are independent of the others in a process of their own
        (``update_process`` says whether the algorithm has any); results do not change."""
        raise NotImplementedError(f"{self.name} has no updates to move to another process")

    def close(self) -> None:  # noqa: B027 - most algorithms have no update process to stop
        """Stop any update process; the algorithm goes on in this process."""

    def prepare(self) -> int:
        """Work before the first episode (RCVL's preliminary acquisition); returns env steps used."""
        return 0

    def diagnostics(self) -> dict[str, float]:
        """Algorithm-specific numbers for the logs (buffer sizes, losses, ...)."""
        return {}

    @abstractmethod
    def learner_state(self) -> dict:
        """Networks, optimisers and buffers, as nested dicts of tensors, arrays and numbers."""

    @abstractmethod
    def load_learner_state(self, state: dict) -> None: ...

    def state_dict(self) -> dict:
        return {
            "learners": self.learner_state(),
            "rngs": {name: rng.bit_generator.state for name, rng in self.rngs.items()},
            "torch_rng": torch.get_rng_state(),
        }

    def load_state_dict(self, state: dict) -> None:
        # torch's optimisers keep the given moment tensors rather than copies: without this copy an
        # agent loaded from a state dict would go on writing into it
        state = copy.deepcopy(state)
        self.load_learner_state(state["learners"])
        for name, rng in self.rngs.items():
            rng.bit_generator.state = state["rngs"][name]
        torch.set_rng_state(state["torch_rng"])
