"""The continuous worlds (MuJoCo PointMaze) and their flat SAC+HER: the environment stepped as
Gymnasium-Robotics steps it, cells as its maze lays them, a lower bound no episode beats, a real
learning run, bit-exact resume and one-line refusals."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import outcome

import subgoal
from subgoal.cli import main
from subgoal.experiments.config import parse_set
from subgoal.experiments.runs.checkpoint import latest_checkpoint
from subgoal.experiments.runs.evaluation import final_test_draws, validation_draws
from subgoal.experiments.runs.trainer import Trainer
from subgoal.experiments.setup import resolve_config
from subgoal.worlds.point_maze import PointMazeWorld

pytest.importorskip("gymnasium_robotics")

# Small networks and few updates: the learning tests run in seconds.
SMALL = [
    "agent.sac.hidden=[64,64]",
    "agent.sac.batch_size=128",
    "agent.sac.lr=0.001",
    "agent.sac.updates_per_step=0.5",
    "agent.sac.learning_starts=300",
    "protocol.eval_every=20",
    "protocol.checkpoint_every=20",
    "protocol.checkpoint_seconds=0",
    "protocol.eval_episodes=20",
    "protocol.test_episodes=100",
]


@pytest.fixture
def two_cells(tmp_path):
    """A maze of two free cells side by side: every task is to reach the neighbouring cell."""
    path = tmp_path / "two.txt"
    path.write_text("..\n")
    return f"PointMaze_{path}"


@pytest.fixture
def three_by_three(tmp_path):
    path = tmp_path / "three.txt"
    path.write_text("...\n...\n...\n")
    return f"PointMaze_{path}"


def _config(env: str, episodes: int, *sets: str, algo: str = "sac-her"):
    learner = "agent.sac." if algo == "sac-her" else "agent.low_continuous."
    small = [s.replace("agent.sac.", learner) for s in SMALL]
    return resolve_config(algo, env=env, episodes=episodes, overrides=parse_set([*small, *sets]))


def test_episodes_step_exactly_as_the_environment_steps_them():
    world = PointMazeWorld("PointMaze_UMaze-v3")
    env = world.env
    rng = np.random.default_rng(0)
    start, _ = world.sample_start_goal(rng)
    env.reset(seed=0)
    env.point_env.set_state(start, np.zeros(2))
    batch, single = world.batch(3), world.batch(1)
    batch.reset(np.repeat(start[None], 3, axis=0))
    single.reset(start[None])
    for _ in range(400):  # into walls and beyond the action bounds, which the environment clips
        action = rng.uniform(-1.5, 1.5, size=2)
        expected = env.step(action)[0]["observation"]
        stepped = batch.step(np.repeat(action[None], 2, axis=0), np.array([0, 2]))
        assert (stepped == expected).all() and (single.step_one(action) == expected).all()
    assert (batch.obs[1] == np.r_[start, 0.0, 0.0]).all()  # a copy not stepped stays where it was
    assert not Path(env.tmp_xml_file_path).exists()  # the maze's model file, once loaded, is not left behind


def test_cells_are_the_mazes_own_and_draws_follow_its_reset_distribution():
    world = PointMazeWorld("PointMaze_Medium-v3")
    maze = world.env.maze
    rng = np.random.default_rng(1)
    starts, goals = world.sample_start_goal(rng, 2000)
    for xy in starts[:200]:
        row, col = maze.cell_xy_to_rowcol(xy)
        assert world.cells.cell_of(xy) == world.cells.cell_at(row, col)
    cells = world.cells.cell_of(np.concatenate([starts, goals]))
    assert (cells >= 0).all()  # never on a wall
    assert (world.cells.cell_of(starts) != world.cells.cell_of(goals)).all()
    offset = np.abs(starts - world.cells.centre(world.cells.cell_of(starts)))
    assert offset.max() <= 0.25 and offset.max() > 0.24  # PointMaze's noise: +-0.25 of a cell
    assert len(np.unique(cells)) == world.cells.n_cells
    assert world.threshold == pytest.approx(0.45, abs=1e-4)


def test_no_episode_takes_fewer_steps_than_the_lower_bound():
    world = PointMazeWorld("PointMaze_UMaze-v3")
    rng = np.random.default_rng(2)
    starts, goals = world.sample_start_goal(rng, 300)
    bound = world.steps_lower_bound(starts, goals)
    # full thrust straight at the goal, the fastest a coordinate can move; in open stretches it
    # arrives, and it must not arrive sooner than the bound
    batch = world.batch(len(starts))
    obs = batch.reset(starts)
    arrived = np.full(len(starts), -1)
    for t in range(1, world.max_steps + 1):
        obs = batch.step(np.sign(goals - obs[:, :2]))
        newly = (arrived < 0) & world.reached(obs[:, :2], goals)
        arrived[newly] = t
    reached = arrived > 0
    assert reached.sum() > 30
    assert (arrived[reached] >= bound[reached]).all()
    # and it is not vacuous: measured, the median episode that arrives takes 1.1 times the bound
    assert np.median(arrived[reached] / bound[reached]) <= 1.3


def test_validation_draws_never_share_a_task_with_the_test():
    world = PointMazeWorld("PointMaze_UMaze-v3")
    starts, goals, _ = final_test_draws(world, 0, 500)
    v_starts, v_goals, _ = validation_draws(world, 0, 500, test_episodes=500)
    test_tasks = set(map(tuple, np.concatenate([starts, goals], axis=1).tolist()))
    assert not test_tasks & set(map(tuple, np.concatenate([v_starts, v_goals], axis=1).tolist()))


def test_sac_her_learns_to_reach_the_neighbouring_cell(tmp_path, two_cells):
    # one gradient step a step (the default): at half of one, seeds 0-5 ended 0.22-1.0; at one, after
    # 60 episodes, 0.65 / 0.87 / 0.90 / 1.0 / 0.77 / 1.0 (AMD EPYC; before the critics' heads ran member
    # by member, rounding otherwise: 0.94 / 0.99 / 1.0 / 1.0 / 0.77 / 1.0). One seed's figure moves
    # with the kernels' rounding, so the median of three seeds is held; the first 20 episodes reach none
    finals = []
    for seed in range(3):
        cfg = _config(two_cells, 60, "agent.sac.updates_per_step=1", f"seed={seed}")
        result = Trainer.create(cfg, tmp_path / f"run{seed}", quiet=True).train()
        assert result["steps_over_optimal"] >= 1.0  # the bound is one
        rows = list(csv.DictReader((tmp_path / f"run{seed}" / "metrics.csv").open()))
        assert float(rows[0]["success_rate"]) <= 0.2
        finals.append(result["success_rate"])
    assert sorted(finals)[1] >= 0.7, finals


def test_sac_her_resumes_bit_exactly(tmp_path, two_cells):
    cfg = _config(two_cells, 40, "protocol.test_at=[20]")
    expected = Trainer.create(cfg, tmp_path / "whole", quiet=True).train()
    out = tmp_path / "stopped"
    Trainer.create(cfg, out, quiet=True).train(stop_when=lambda test: True)
    assert latest_checkpoint(out / "checkpoints").name == "ep-0000020"
    resumed = Trainer.resume(out, quiet=True).train()
    assert outcome(resumed) == outcome(expected)
    strip = lambda p: [{k: v for k, v in r.items() if "seconds" not in k} for r in csv.DictReader(p.open())]  # noqa: E731
    assert strip(out / "metrics.csv") == strip(tmp_path / "whole" / "metrics.csv")


def test_rcvl_on_a_small_continuous_maze_succeeds(tmp_path, three_by_three):
    # measured: test success 0.93 after 80 episodes, 0.38 subgoals an episode (seed 0, AMD EPYC);
    # the first evaluation reaches 0.05
    cfg = _config(three_by_three, 80, algo="rcvl")
    result = Trainer.create(cfg, tmp_path / "run", quiet=True).train()
    assert result["success_rate"] >= 0.8
    assert "subgoals_per_episode" in result and result["steps_over_optimal"] >= 1.0
    rows = list(csv.DictReader((tmp_path / "run" / "metrics.csv").open()))
    assert float(rows[0]["success_rate"]) <= 0.3 and float(rows[0]["subgoals_per_episode"]) > 1


@pytest.mark.parametrize("algo", ["rcvl", "lrgp"])
def test_a_hierarchy_on_a_continuous_world_resumes_bit_exactly(tmp_path, two_cells, algo):
    cfg = _config(two_cells, 40, "protocol.test_at=[20]", algo=algo)
    expected = Trainer.create(cfg, tmp_path / "whole", quiet=True).train()
    out = tmp_path / "stopped"
    Trainer.create(cfg, out, quiet=True).train(stop_when=lambda test: True)
    resumed = Trainer.resume(out, quiet=True).train()
    # as JSON text, so that a NaN (no success to measure steps by) equals a NaN
    assert json.dumps(outcome(resumed), sort_keys=True) == json.dumps(outcome(expected), sort_keys=True)


def test_a_run_draws_its_continuous_episodes(tmp_path, two_cells):
    out = tmp_path / "run"
    Trainer.create(_config(two_cells, 20, "agent.sac.learning_starts=100"), out, quiet=True).train()
    assert main(["render", str(out), "--episodes", "2"]) == 0
    assert sorted(p.name for p in (out / "pictures").iterdir()) == ["episode-0.png", "episode-1.png"]
    run = subgoal.load(out)  # and it acts on PointMaze's own observations
    action = run.act({"observation": np.array([0.2, 0.1, 0.0, 0.0]), "desired_goal": np.array([0.5, 0.0])})
    assert action.shape == (2,) and (np.abs(action) <= 1).all()


@pytest.mark.parametrize(
    "algo, env, message",
    [
        ("ddqn-her", "PointMaze_UMaze-v3", "ddqn-her runs on grid worlds, and PointMaze_UMaze-v3 is a continuous"),
        ("rcrl", "PointMaze_UMaze-v3", "rcrl runs on grid worlds"),
        ("sac-her", "FourRooms-15x15", "sac-her runs on continuous worlds, and FourRooms-15x15 is a grid world"),
        ("sac-her", "PointMaze_Nowhere", "unknown continuous world 'PointMaze_Nowhere'"),
    ],
)
def test_a_world_of_the_other_kind_or_an_unknown_one_is_refused_in_one_line(tmp_path, capsys, algo, env, message):
    argv = ["train", "--algo", algo, "--env", env, "--episodes", "10", "--out", str(tmp_path / "r"), "--quiet"]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err and not (tmp_path / "r").exists()


def test_a_study_runs_a_continuous_world_and_its_report_calls_the_optimum_a_bound(tmp_path, two_cells):
    spec = {
        "name": "tiny-continuous",
        "algos": ["sac-her"],
        "envs": [two_cells],
        "seeds": 1,
        "episodes": 20,
        "set": {k: int(v) for k, v in (s.split("=") for s in SMALL) if k.startswith("protocol.")},
        "algo_set": {"sac-her": {"agent.sac.learning_starts": 100, "agent.sac.hidden": [32, 32]}},
    }
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(spec))
    assert main(["study", str(path), "--out", str(tmp_path / "out"), "--workers", "1"]) == 0
    report = (tmp_path / "out" / "report.md").read_text()
    assert "a lower bound on any episode's steps" in report


def test_the_oracle_refuses_a_continuous_world_in_one_line(capsys):
    assert main(["oracle", "PointMaze_Medium-v3"]) == 2
    err = capsys.readouterr().err.strip()
    assert "continuous world: no exact oracle" in err and "\n" not in err
