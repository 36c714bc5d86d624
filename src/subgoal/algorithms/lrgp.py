"""LRGP, the thesis's hierarchical baseline (Palliser Sans 2021; thesis §4.1, Table 5.5).

The goal-stack episode of Algorithm 4 (``goal_stack.py``) with the SAC actor as the proposer
and the set of *allowed* (visited) goals (``proposers.ActorProposer``): a proposal that is not
allowed, or lies on the cell of the state or target, is penalised with -H_h during training; at
test time a refused proposal makes the next one noisy.
"""

from __future__ import annotations

from dataclasses import dataclass

from subgoal.algorithms.goal_stack import GoalStackRunner
from subgoal.algorithms.hierarchical import HierarchicalAgent, HierarchyConfig
from subgoal.algorithms.proposers import ActorProposer
from subgoal.worlds.core import GoalMode, World


@dataclass
class LRGPConfig(HierarchyConfig):
    """LRGP. ``goal_mode="position"`` is the original 2-D LRGP; ``"pose"`` the 3-D variant the
    thesis compares against. The default keeps the original.

    Attributes:
        require_allowed: Unvisited proposals are illegal (with the epsilon override), as the original.
    """

    goal_mode: GoalMode = "position"
    require_allowed: bool = True


class LRGP(HierarchicalAgent):
    """LRGP: the goal stack of Algorithm 4 with the actor's proposals over the allowed goals."""

    name = "lrgp"

    def __init__(self, world: World, cfg: LRGPConfig, seed: int):
        super().__init__(world, cfg, seed)
        self.compose(ActorProposer(self.grid, self.learners.high, cfg.require_allowed), GoalStackRunner)
