"""Subgoals proposed by the SAC actor and filtered by the goals visited so far — the proposer
LRGP and RCRL share (original-code.md §2.2-2.3).

During training a proposal that is not *allowed* (never visited) is illegal unless exploration
overrides it; at test time a refused proposal makes the next one noisy, integer offsets in
{-1, 0, 1} drawn from the evaluation's stream.
"""

from __future__ import annotations

import numpy as np

from subgoal.algorithms.goal_stack import EpisodeRecord, GoalStackHierarchy


class ActorProposals(GoalStackHierarchy):
    """A goal-stack hierarchy whose proposer is the SAC actor with an allowed-goal filter.

    Its config needs ``require_allowed``: whether unvisited proposals are illegal.
    """

    def __init__(self, world, cfg, seed: int):
        super().__init__(world, cfg, seed)
        self.allowed = np.zeros(world.n_goals, dtype=bool)

    def propose(self, state, target, train, memo):
        return self.actor_proposal(state, target, train, memo, lambda sg: sg < 0 or not self.allowed[sg])

    def is_legal(self, state, subgoal, target, explore):
        if not super().is_legal(state, subgoal, target, explore):
            return False
        return explore or not self.cfg.require_allowed or bool(self.allowed[subgoal])

    def end_of_episode(self, record: EpisodeRecord) -> None:
        super().end_of_episode(record)
        visited = np.asarray(record.solution + record.low_next + record.low_states, dtype=np.int64)
        self.allowed[self.world.goal_of_pose(visited)] = True

    def diagnostics(self):
        return {**super().diagnostics(), "allowed": float(self.allowed.sum())}

    def learner_state(self):
        return {**super().learner_state(), "allowed": self.allowed}

    def load_learner_state(self, state):
        super().load_learner_state(state)
        self.allowed[...] = state["allowed"]
