"""LRGP, the thesis's hierarchical baseline (Palliser Sans 2021; thesis §4.1, Table 5.5).

The goal-stack hierarchy of ``goal_stack.py`` with the SAC actor as the
proposer and a set of *allowed* goals (those the agent has visited): a proposal
that is not allowed, or lies on the cell of the state or target, is penalised
with -H_h during training. At test time a refused proposal makes the next one
noisy (integer offsets in {-1, 0, 1}), as the original.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from subgoal.algorithms.goal_stack import EpisodeRecord, GoalStackHierarchy, HierarchyConfig
from subgoal.worlds.core import World


@dataclass
class LRGPConfig(HierarchyConfig):
    """LRGP. ``goal_mode="position"`` is the original 2-D LRGP; ``"pose"`` the 3-D variant the
    thesis compares against. The default keeps the original."""

    goal_mode: str = "position"


class LRGP(GoalStackHierarchy):
    name = "lrgp"

    def __init__(self, world: World, cfg: LRGPConfig, seed: int):
        super().__init__(world, cfg, seed)
        self.allowed = np.zeros(world.n_goals, dtype=bool)

    def propose(self, state, target, final_goal, train, memo):
        noise = None
        if not train and memo.pop("refused", False):
            noise = memo["rng"].integers(-1, 2, size=self.high.n_act)
        subgoal, action = self.high.propose(state, target, deterministic=not train, noise=noise)
        if not train and (subgoal < 0 or not self.allowed[subgoal]):
            memo["refused"] = True
        return subgoal, action

    def is_legal(self, state, subgoal, target, explore):
        return super().is_legal(state, subgoal, target, explore) and (explore or bool(self.allowed[subgoal]))

    def end_of_episode(self, record: EpisodeRecord) -> None:
        super().end_of_episode(record)
        visited = np.asarray(record.solution + record.low_next, dtype=np.int64)
        self.allowed[self.world.goal_of_pose(visited)] = True

    def diagnostics(self):
        return {**super().diagnostics(), "allowed": float(self.allowed.sum())}

    def learner_state(self):
        return {**super().learner_state(), "allowed": self.allowed}

    def load_learner_state(self, state):
        super().load_learner_state(state)
        self.allowed[...] = state["allowed"]
