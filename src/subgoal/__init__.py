"""subgoal: goal-conditioned hierarchical reinforcement learning in discrete worlds."""

from subgoal.worlds import register_all

__version__ = "0.1.0"

register_all()
