"""The cell abstraction of continuous 2-D goal spaces: positions to cells and back, exact cell
paths, and environments it refuses."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from subgoal.errors import UsageError
from subgoal.worlds.cells import CellMap

U_MAZE = [[1, 1, 1, 1, 1], [1, 0, 0, 0, 1], [1, 1, 1, 0, 1], [1, 0, 0, 0, 1], [1, 1, 1, 1, 1]]


def test_positions_map_to_cells_and_centres_back():
    cells = CellMap(np.array(U_MAZE) == 1, cell_size=2.0, centre_xy=(1.0, -1.0))
    assert cells.n_cells == 7
    centres = cells.centre(np.arange(cells.n_cells))
    assert (cells.cell_of(centres) == np.arange(cells.n_cells)).all()
    rng = np.random.default_rng(0)
    jitter = rng.uniform(-0.99, 0.99, size=(cells.n_cells, 50, 2))  # anywhere inside the cell
    assert (cells.cell_of(centres[:, None, :] + jitter) == np.arange(cells.n_cells)[:, None]).all()
    assert cells.cell_of(np.array([[1.0, -1.0]]))[0] == -1  # the grid's centre is a wall here
    assert cells.cell_of(np.array([[100.0, 0.0]]))[0] == -1  # outside the grid
    top_left = cells.cell_at(1, 1)
    assert np.allclose(cells.centre(top_left), [1.0 - 5.0 + 3.0, -1.0 + 5.0 - 3.0])


def test_cell_paths_are_the_breadth_first_shortest_ones():
    cells = CellMap(np.array(U_MAZE) == 1, cell_size=1.0)
    start, goal = cells.cell_at(1, 1), cells.cell_at(3, 1)
    path = cells.path(start, goal)
    rowcol = [tuple(cells.free_rowcol[c]) for c in path]
    assert rowcol == [(1, 1), (1, 2), (1, 3), (2, 3), (3, 3), (3, 2), (3, 1)]
    assert cells.distances()[start, goal] == 6
    walled = np.ones((3, 5), dtype=bool)
    walled[1, 1] = walled[1, 3] = False  # two free cells with a wall between them
    apart = CellMap(walled, 1.0)
    assert apart.path(0, 1) is None and np.isinf(apart.distances()[0, 1])


def test_a_map_without_a_free_cell_or_an_env_without_a_2d_goal_is_refused():
    with pytest.raises(UsageError, match="no free cell"):
        CellMap(np.ones((3, 3), dtype=bool), 1.0)
    with pytest.raises(UsageError, match="no 2-D goal space") as refused:
        CellMap.of_env(gym.make("CartPole-v1"))
    assert "\n" not in str(refused.value)


def test_point_maze_cells_agree_with_the_maze_itself():
    robotics = pytest.importorskip("gymnasium_robotics")
    gym.register_envs(robotics)
    env = gym.make("PointMaze_UMaze-v3", maze_map=U_MAZE)
    Path(env.unwrapped.tmp_xml_file_path).unlink()  # the library's model file, loaded already
    maze = env.unwrapped.maze
    cells = CellMap.of_env(env)
    assert cells.n_cells == 7 and cells.cell_size == maze.maze_size_scaling
    for cell in range(cells.n_cells):
        row, col = cells.free_rowcol[cell]
        assert np.allclose(cells.centre(cell), maze.cell_rowcol_to_xy(np.array([row, col])))
    rng = np.random.default_rng(1)
    for _ in range(20):
        obs, _ = env.reset(seed=int(rng.integers(1 << 30)))
        row, col = maze.cell_xy_to_rowcol(obs["achieved_goal"])
        assert cells.cell_of(obs["achieved_goal"]) == cells.cell_at(int(row), int(col))
