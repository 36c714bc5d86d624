"""Generated mazes: deterministic per seed, connected, perfect ones a tree, braided ones with loops
and no dead ends; named like every world and refused with one line when the name is bad."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from subgoal.cli import main
from subgoal.worlds import World, register_world, resolve_layout
from subgoal.worlds.mazes import maze_walls


def passages(walls: np.ndarray) -> tuple[int, int, np.ndarray]:
    """(rooms, passages between rooms, open sides per room) of a maze's walls."""
    free = ~walls
    rooms = free[0::2, 0::2]
    horizontal = free[0::2, 1::2]  # the cell between two rooms side by side
    vertical = free[1::2, 0::2]
    sides = np.zeros(rooms.shape, dtype=int)
    sides[:, :-1] += horizontal
    sides[:, 1:] += horizontal
    sides[:-1, :] += vertical
    sides[1:, :] += vertical
    return int(rooms.sum()), int(horizontal.sum() + vertical.sum()), sides


@pytest.mark.parametrize("size", [(5, 5), (11, 11), (21, 21), (33, 15)])
def test_perfect_mazes_are_trees_and_the_same_for_the_same_seed(size):
    width, height = size
    walls = maze_walls(width, height, seed=3)
    assert walls.shape == (height, width)
    assert np.array_equal(walls, maze_walls(width, height, seed=3))
    assert not np.array_equal(walls, maze_walls(width, height, seed=4))
    rooms, links, _ = passages(walls)
    assert rooms == ((width + 1) // 2) * ((height + 1) // 2)
    assert links == rooms - 1  # connected (the layout checks it) with one path between any two cells
    assert walls[1::2, 1::2].all()  # the cells between four rooms stay walls
    resolve_layout(f"Maze-{width}x{height}-s3")  # a layout refuses unreachable cells


def test_braided_mazes_have_loops_and_no_dead_ends():
    walls = maze_walls(21, 21, seed=1, braid=True)
    rooms, links, sides = passages(walls)
    assert links > rooms - 1 and (sides >= 2).all()
    perfect = maze_walls(21, 21, seed=1)
    assert (walls <= perfect).all()  # braiding only opens walls


def test_mazes_are_worlds_of_every_command(capsys):
    assert main(["oracle", "BraidMaze-21x21-s1"]) == 0
    assert "free cells                    253" in capsys.readouterr().out
    assert main(["envs"]) == 0
    assert "Maze-21x21-s0" in capsys.readouterr().out
    env = gym.make(register_world("Maze-15x9-s2"))
    obs, _ = env.reset(seed=0)
    assert World(resolve_layout("subgoal/Maze-15x9-s2-v0")).n_cells == env.unwrapped.world.n_cells
    assert obs["state"].shape == (3,)
    for bad in ("Maze-20x21-s1", "Maze-3x3-s0", "BraidMaze-21x21-s99999999999"):
        assert main(["oracle", bad]) == 2
        err = capsys.readouterr().err.strip()
        assert "maze" in err and "\n" not in err
