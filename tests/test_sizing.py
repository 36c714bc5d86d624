"""Defaults that follow the world's size: the rule on small and large worlds, the presets it leaves alone."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.sparse.csgraph import shortest_path

from subgoal.algorithms.rcvl import RCVL
from subgoal.experiments.setup import resolve_config
from subgoal.experiments.sizing import sized_defaults
from subgoal.worlds import N_DIRS, World, resolve_layout


def exact_cell_diameter(name: str) -> int:
    """All pairs, through the world's own moves (the oracle's graph collapsed to cells)."""
    world = World(resolve_layout(name))
    n = world.n_cells
    cells = np.arange(world.n_poses) // N_DIRS
    nxt = world.next_pose // N_DIRS
    adjacency = np.zeros((n, n), dtype=bool)
    adjacency[np.repeat(cells, nxt.shape[1]), nxt.ravel()] = True
    np.fill_diagonal(adjacency, False)
    return int(shortest_path(adjacency, unweighted=True).max())


WORLDS = ["FourRooms-15x15", "Empty-15x15", "Maze-11x11-s0", "Maze-21x21-s1", "NineRooms-17x17"]


@pytest.mark.parametrize("name", WORLDS)
def test_the_sweeps_find_the_longest_path(name):
    assert resolve_layout(name).cell_diameter() == exact_cell_diameter(name)


def test_worlds_up_to_the_thesis_size_keep_every_default():
    for name in ("FourRooms-15x15", "Empty-15x15", "FourRooms-10x10", "Empty-5x5"):
        assert sized_defaults(resolve_layout(name), RCVL) == {}
    cfg = resolve_config("rcvl", env="FourRooms-15x15")
    assert cfg.agent.high_horizon == 15 and cfg.protocol.max_episode_steps is None
    assert cfg.agent.test_budget_factor == 2  # not sized: a greedy episode has 2 H_h proposals in any world
    assert cfg.agent.memory_search == "never" and not cfg.agent.retry_loops
    assert cfg.agent.step_tiebreak_margin == 1.0 and cfg.agent.her.window == 0 and not cfg.agent.low_break_loops
    assert cfg.agent.low.gamma == 1.0


def test_larger_worlds_get_horizons_and_step_limits_from_their_longest_path():
    cfg = resolve_config("rcvl", env="FourRooms-31x31")  # longest path 60 moves: k = 60 / 28
    assert cfg.agent.high_horizon == 33 and cfg.protocol.max_episode_steps == 258
    assert cfg.agent.test_budget_factor == 2 and cfg.agent.proposal_budget(train=False) == 66
    assert cfg.agent.memory_search == "test" and cfg.agent.retry_loops  # RCVL's long-world decisions
    assert cfg.agent.step_tiebreak_margin == 4.0 and cfg.agent.her.window == 16 and cfg.agent.low_break_loops
    assert cfg.agent.low.gamma == 0.98 and cfg.agent.high.gamma == 1.0
    lrgp = resolve_config("lrgp", env="FourRooms-31x31")
    assert lrgp.agent.high_horizon == 33 and not lrgp.agent.retry_loops  # measured for RCVL only
    assert lrgp.agent.her.window == 0 and lrgp.agent.low.gamma == 1.0
    maze = resolve_config("ddqn-her", env="Maze-21x21-s0")  # 158 moves, above the world's 168 steps
    assert maze.protocol.max_episode_steps == 678 and not hasattr(maze.agent, "high_horizon")
    explicit = resolve_config("rcvl", env="FourRooms-31x31", overrides={"agent": {"high_horizon": 20}})
    assert explicit.agent.high_horizon == 20 and explicit.protocol.max_episode_steps == 258
    assert explicit.agent.proposal_budget(train=False) == 40


@pytest.mark.parametrize("preset", ["thesis", "original"])
def test_the_thesis_and_original_presets_are_never_sized(preset):
    small = dataclasses.asdict(resolve_config("rcvl", preset=preset, env="FourRooms-15x15"))
    large = dataclasses.asdict(resolve_config("rcvl", preset=preset, env="FourRooms-31x31"))
    assert large.pop("env") == "FourRooms-31x31" and small.pop("env") == "FourRooms-15x15"
    assert large == small  # every key
