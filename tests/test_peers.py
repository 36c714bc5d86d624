"""The peers: SoRB's planner and agent, tabular HierQ with 2 and 3 levels, the validation stream."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from helpers import outcome

from subgoal.algorithms.flat import FlatDDQN
from subgoal.cli import main
from subgoal.experiments.config import parse_set
from subgoal.experiments.runs.checkpoint import latest_checkpoint
from subgoal.experiments.runs.evaluation import final_test_draws, validation_draws
from subgoal.experiments.runs.trainer import Trainer
from subgoal.experiments.setup import resolve_config
from subgoal.hierarchy.waypoint_graph import WaypointGraph
from subgoal.worlds import World, resolve_layout
from subgoal.worlds.oracle import Oracle


def _config(algo: str, env: str, episodes: int, *sets: str):
    protocol = [
        "protocol.eval_every=50",
        "protocol.checkpoint_every=50",
        "protocol.checkpoint_seconds=0",
        "protocol.test_episodes=200",
    ]
    return resolve_config(algo, env=env, episodes=episodes, overrides=parse_set([*protocol, *sets]))


def test_the_planner_over_exact_one_step_edges_finds_the_breadth_first_shortest_path():
    world = World(resolve_layout("FourRooms-10x10"), "pose")
    oracle = Oracle(world)
    poses = np.arange(world.n_poses)
    legs = oracle.pose_distances(poses).astype(np.float64)
    graph = WaypointGraph(legs, max_dist=1)  # only single actions are edges: the pose graph itself
    rng = np.random.default_rng(0)
    starts, goals = world.sample_start_goal(rng, 40)
    for start, goal in zip(starts.tolist(), goals.tolist()):
        path, length = graph.plan(legs[start], legs[:, goal], legs[start, goal])
        optimum = legs[start, goal]
        if optimum <= 1:
            assert path == [] and length == optimum
            continue
        walk = [start, *[node for node in path if node not in (start, goal)], goal]  # its ends are nodes too
        assert length == optimum and len(walk) - 1 == optimum
        assert all(legs[a, b] == 1 for a, b in zip(walk, walk[1:]))  # every leg is one action


def test_the_planner_goes_straight_when_no_path_joins_the_graph():
    legs = np.array([[0.0, 9.0], [9.0, 0.0]])
    graph = WaypointGraph(legs, max_dist=3)
    assert graph.edges == 0
    assert graph.plan(np.array([9.0, 9.0]), np.array([9.0, 9.0]), direct=20.0) == ([], np.inf)
    assert graph.plan(np.array([1.0, 9.0]), np.array([9.0, 1.0]), direct=2.5) == ([], 2.5)


@pytest.mark.parametrize(
    "algo, env, episodes, sets, threshold",
    [
        # thresholds a little below the values these seeds measured: 1.000, 0.985, 0.995, 0.850, 0.815
        ("sorb", "Empty-5x5", 600, (), 0.97),
        ("hierq", "Empty-5x5", 600, (), 0.95),
        ("hierq", "Empty-5x5", 600, ("agent.levels=3",), 0.95),
        ("hierq", "FourRooms-10x10", 5000, (), 0.8),
        ("hierq", "FourRooms-10x10", 5000, ("agent.levels=3",), 0.77),
    ],
)
def test_a_peer_learns_a_small_world(tmp_path, algo, env, episodes, sets, threshold):
    result = Trainer.create(_config(algo, env, episodes, *sets), tmp_path / "run", quiet=True).train()
    assert result["success_rate"] >= threshold


def test_sorb_beats_its_own_low_level_and_without_edges_is_that_low_level(tmp_path):
    run = tmp_path / "sorb"
    result = Trainer.create(_config("sorb", "FourRooms-10x10", 1000), run, quiet=True).train()
    assert result["graph_nodes"] > 0 and result["graph_edges"] > 0 and result["planning_wall_seconds_per_episode"] > 0
    trainer = Trainer.load(run, quiet=True)
    starts, goals, rng = final_test_draws(trainer.world, 0, 200)
    alone = FlatDDQN.test(trainer.algo, starts, goals, rng)  # the same network, walking straight to the goal
    trainer.cfg.agent.max_dist = 1e-9  # no edge, no leg short enough: every episode walks straight
    unplanned = trainer.algo.test(starts, goals, rng)
    assert (unplanned.steps == alone.steps).all() and unplanned.subgoals.sum() == 0
    assert result["success_rate"] >= alone.success.mean() + 0.1


@pytest.mark.parametrize(
    "algo, env, sets",
    [
        ("sorb", "Empty-5x5", ()),
        ("hierq", "Empty-5x5", ()),
        ("hierq", "Empty-5x5", ("agent.levels=3",)),
        ("hierq", "Empty-5x5-slip25", ()),
        ("rcvl", "Empty-5x5-slip25", ()),
    ],
)
def test_a_peer_resumes_bit_exactly(tmp_path, algo, env, sets):
    cfg = _config(algo, env, 150, *sets, "protocol.test_at=[100]")
    reference = Trainer.create(cfg, tmp_path / "whole", quiet=True)
    expected = reference.train()
    out = tmp_path / "stopped"
    Trainer.create(cfg, out, quiet=True).train(stop_when=lambda test: True)
    assert latest_checkpoint(out / "checkpoints").name == "ep-0000100"
    resumed = Trainer.resume(out, quiet=True).train()
    assert outcome(resumed) == outcome(expected)
    for name in ("metrics.csv", "diagnostics.csv"):
        assert _without_timings(out / name) == _without_timings(tmp_path / "whole" / name)


def _without_timings(path):
    return [{k: v for k, v in row.items() if "seconds" not in k} for row in csv.DictReader(path.open())]


def test_hierq_refuses_a_world_whose_tables_do_not_fit(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("SUBGOAL_MEMORY_LIMIT", "1e9")  # the world fits; 904^3 subgoal values do not
    argv = ["train", "--algo", "hierq", "--env", "FourRooms-31x31", "--episodes", "50", "--out", str(tmp_path / "r")]
    assert main([*argv, "--quiet"]) != 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "HierQ's Q-tables" in err[0] and "Traceback" not in err[0]


@pytest.mark.parametrize("env, mode", [("Empty-5x5", "position"), ("FourRooms-15x15", "pose")])
def test_validation_draws_never_share_a_task_with_the_test(env, mode):
    world = World(resolve_layout(env), mode)
    for seed in range(3):
        starts, goals, _ = final_test_draws(world, seed, 1000)
        v_starts, v_goals, _ = validation_draws(world, seed, 2000, test_episodes=1000)
        assert len(v_starts) == 2000
        assert not set(zip(v_starts.tolist(), v_goals.tolist())) & set(zip(starts.tolist(), goals.tolist()))
        assert (v_starts // 4 != world.goal_cell(v_goals)).all()  # still the reset distribution's tasks


def test_eval_on_the_validation_stream_says_so_and_writes_nothing(tmp_path, capsys):
    run = tmp_path / "run"
    Trainer.create(_config("hierq", "Empty-5x5", 100), run, quiet=True).train()
    saved = (run / "test.json").read_text()
    assert main(["eval", str(run), "--stream", "validation", "--episodes", "100", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["stream"] == "validation" and result["test_episodes"] == 100
    assert (run / "test.json").read_text() == saved


def test_a_test_in_a_slippery_world_slips_on_its_own_stream(tmp_path):
    run = tmp_path / "run"
    Trainer.create(_config("ddqn-her", "FourRooms-10x10-slip25", 50), run, quiet=True).train()
    trainer = Trainer.load(run, quiet=True)
    training_stream = trainer.algo.rngs["slip"].bit_generator.state
    first, second = (trainer.final_test(write=False) for _ in range(2))
    assert trainer.algo.rngs["slip"].bit_generator.state == training_stream
    assert outcome(first) == outcome(second)


def test_options_are_chosen_on_validation_draws_and_only_the_choice_meets_the_test(tmp_path, capsys):
    run = tmp_path / "run"
    Trainer.create(_config("sorb", "FourRooms-10x10", 300), run, quiet=True).train()
    record_file = tmp_path / "choice.json"
    argv = ["choose", str(run), "--try", "agent.max_dist=1e-9,5", "--try", "agent.waypoint_match=pose,cell"]
    assert main([*argv, "--episodes", "100", "--out", str(record_file)]) == 0
    record = json.loads(record_file.read_text())
    assert record["chosen_on"] == "validation" and len(record["candidates"]) == 4
    ranked = enumerate(record["candidates"])  # best success, then shorter paths, then listed first
    best = max(ranked, key=lambda ic: (ic[1]["validation_success"], -ic[1]["validation_steps_over_optimal"], -ic[0]))
    assert record["chosen"] == best[1]["options"]
    trainer = Trainer.load(run, quiet=True)
    trainer.cfg.agent.max_dist = record["chosen"]["agent.max_dist"]
    trainer.cfg.agent.waypoint_match = record["chosen"]["agent.waypoint_match"]
    assert outcome(record["test"][0]) == {"run": str(run), **outcome(trainer.final_test(write=False))}
    assert "(chosen)" in capsys.readouterr().out
    assert main(["choose", str(run), "--try", "agent.q.lr=0.1"]) == 2
    err = capsys.readouterr().err.strip()
    assert "only the test-time options of sorb" in err and "\n" not in err
