"""The worlds: layouts, the fast core, Gymnasium environments, oracle and pictures."""

from subgoal.worlds.batched import BatchedWorld
from subgoal.worlds.core import GOAL_MODES, N_ACTIONS, N_DIRS, World
from subgoal.worlds.env import GoalDictView, GridEnv
from subgoal.worlds.layout import Layout
from subgoal.worlds.limits import WorldTooLarge, check_oracle_fits, check_render_fits, check_run_fits
from subgoal.worlds.oracle import Oracle
from subgoal.worlds.registry import (
    WORLDS,
    is_map_path,
    make_env,
    register_all,
    register_world,
    resolve_layout,
    world_name,
    world_slip,
)

__all__ = [
    "BatchedWorld",
    "GOAL_MODES",
    "GoalDictView",
    "GridEnv",
    "Layout",
    "N_ACTIONS",
    "N_DIRS",
    "Oracle",
    "WORLDS",
    "World",
    "WorldTooLarge",
    "check_oracle_fits",
    "check_render_fits",
    "check_run_fits",
    "is_map_path",
    "make_env",
    "register_all",
    "register_world",
    "resolve_layout",
    "world_name",
    "world_slip",
]
