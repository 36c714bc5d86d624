"""Subgoal proposers every two-level agent can use: the SAC actor's proposal, and the actor
filtered by the goals visited so far, the proposer LRGP and RCRL share (docs/reference/original-code.md).
RCVL's vicinity proposer (Algorithm 6) lives in ``rcvl.py``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from subgoal.hierarchy.episode import EpisodeContext, EpisodeRecord
from subgoal.hierarchy.lockstep import Episode, Read
from subgoal.learners.sac import GoalSAC
from subgoal.worlds.core import N_DIRS, World


def off_own_cells(world: World, state: int, subgoal: int, target: int) -> bool:
    """Thesis §4.3.3: a proposal on the cell of the current state or of the target is worthless."""
    return subgoal >= 0 and int(world.goal_cell(subgoal)) not in (int(world.goal_cell(target)), state // N_DIRS)


def actor_proposal(
    high: GoalSAC, state: int, target: int, ctx: EpisodeContext, refused: Callable[[int], bool]
) -> Episode[tuple[int, int]]:
    """The SAC actor's proposal: sampled in training, deterministic at test. At test, after a
    proposal ``refused(subgoal)`` rejects, the next one is perturbed by integer offsets in
    {-1, 0, 1} drawn from the episode's stream (LRGP's remedy) instead of repeating it. The
    actor's output is a read (``lockstep.py``)."""
    noise = None
    if not ctx.train and ctx.refused:
        ctx.refused = False
        noise = ctx.test_rng.integers(-1, 2, size=high.n_act)
    out = yield Read(high.actor_out, (state, target))
    subgoal, action = high.proposal_of(out, deterministic=not ctx.train, noise=noise)
    if not ctx.train and refused(subgoal):
        ctx.refused = True
    return subgoal, action


class ActorProposer:
    """The SAC actor with an allowed-goal filter: during training a proposal that was never visited
    is illegal unless exploration overrides it (``require_allowed``); at test a proposal on a wall
    or off the visited goals makes the next one noisy.

    Args:
        world: The world.
        high: The high-level SAC.
        require_allowed: Whether unvisited proposals are illegal in training.
    """

    def __init__(self, world: World, high: GoalSAC, require_allowed: bool):
        self.world, self.high, self.require_allowed = world, high, require_allowed
        self.allowed = np.zeros(world.n_goals, dtype=bool)

    def propose(self, state: int, target: int, ctx: EpisodeContext) -> Episode[tuple[int, int]]:
        return actor_proposal(self.high, state, target, ctx, lambda sg: sg < 0 or not self.allowed[sg])

    def is_legal(self, state: int, subgoal: int, target: int, explore: bool) -> bool:
        if not off_own_cells(self.world, state, subgoal, target):
            return False
        return explore or not self.require_allowed or bool(self.allowed[subgoal])

    def observe(self, record: EpisodeRecord) -> None:
        """Every goal the episode visited becomes allowed."""
        visited = np.asarray(record.solution + record.low_next + record.low_states, dtype=np.int64)
        self.allowed[self.world.goal_of_pose(visited)] = True

    def diagnostics(self) -> dict[str, float]:
        return {"allowed": float(self.allowed.sum())}

    def state_dict(self) -> dict:
        return {"allowed": self.allowed}

    def load_state_dict(self, state: dict) -> None:
        self.allowed[...] = state["allowed"]
