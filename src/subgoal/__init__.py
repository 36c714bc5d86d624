"""subgoal: goal-conditioned hierarchical reinforcement learning in discrete worlds."""

from subgoal.algorithms import register_algorithm
from subgoal.api import Run, load, train
from subgoal.worlds import register_all

__version__ = "0.1.0"
__all__ = ["Run", "load", "register_algorithm", "train"]

register_all()
