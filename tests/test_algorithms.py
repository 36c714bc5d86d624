"""The hierarchical algorithms end to end: real learning runs, and exact resume."""

from __future__ import annotations

import json

import pytest
from helpers import metrics_without_wall, outcome, stop_at, train

from subgoal.cli import main
from subgoal.experiments.plots import read_metrics
from subgoal.experiments.setup import resolve_config
from subgoal.experiments.trainer import Trainer


def test_lrgp_learns_empty_5x5(tmp_path):
    """A real learning run: fixed seed, 300 episodes, greedy test success >= 0.8 (measured 0.94 at 300)."""
    run = train(tmp_path, "lrgp", algo="lrgp", episodes=300, extra=["--set", "protocol.test_episodes=200"])
    result = json.loads((run / "test.json").read_text())
    assert result["success_rate"] >= 0.8
    assert result["subgoals_per_episode"] > 0 and 0 < result["low_success"] <= 1


def test_rcvl_learns_four_rooms_9x9(tmp_path):
    """A real learning run: FourRooms 9x9 ("10x10"), 700 episodes, seed 0, a 200-episode test.

    Measured with today's defaults (2026-12-16, session 7): success 0.93, steps / optimal 1.241.
    The bars leave a margin for floating-point differences between machines, not for a worse agent:
    success >= 0.85 (0.08 below), steps / optimal <= 1.35 (0.11 above)."""
    run = train(
        tmp_path,
        "rcvl",
        algo="rcvl",
        env="FourRooms-10x10",
        episodes=700,
        extra=["--set", "protocol.test_episodes=200"],
    )
    result = json.loads((run / "test.json").read_text())
    assert result["success_rate"] >= 0.85
    assert result["steps_over_optimal"] <= 1.35
    vicinity = read_metrics(run)["vicinity_mean_size"]  # diagnostics.csv, one row an evaluation
    assert len(vicinity) == 700 // 25 and vicinity[-1] > vicinity[0] > 0  # the memory fills as it trains


def test_rcvl_learns_a_generated_braided_maze_11x11(tmp_path):
    """A real learning run in a generated world: BraidMaze-11x11-s0 (74 cells, longest shortest
    path 42, H_h 17 by the size rule), 1000 episodes, seed 0, a 200-episode test.

    Measured with today's defaults (2026-12-17, session 12): success 0.88, steps / optimal 1.595
    (a perfect maze, Maze-11x11-s0, reaches 0.57 in as many episodes). The bars leave the margin of
    the 9x9 test: success >= 0.80, steps / optimal <= 1.70."""
    run = train(
        tmp_path,
        "rcvl",
        algo="rcvl",
        env="BraidMaze-11x11-s0",
        episodes=1000,
        extra=["--set", "protocol.test_episodes=200"],
    )
    result = json.loads((run / "test.json").read_text())
    assert result["success_rate"] >= 0.80
    assert result["steps_over_optimal"] <= 1.70


@pytest.mark.parametrize("algo", ["rcvl", "lrgp"])
def test_hierarchy_resume_matches_an_uninterrupted_run(tmp_path, algo, monkeypatch):
    extra = ["--set", "agent.preliminary.samples=20"] if algo == "rcvl" else []
    reference = train(tmp_path, "ref", algo=algo, env="FourRooms-5x5", episodes=75, extra=extra)
    cfg = resolve_config(
        algo,
        env="FourRooms-5x5",
        seed=0,
        overrides={
            "protocol": {
                "episodes": 75,
                "eval_every": 25,
                "eval_episodes": 20,
                "test_episodes": 50,
                "checkpoint_every": 25,
            },
            **({"agent": {"preliminary": {"samples": 20}}} if algo == "rcvl" else {}),
        },
    )
    out = tmp_path / "cut"
    trainer = Trainer.create(cfg, out, quiet=True)
    stop_at(trainer, 60, monkeypatch)
    with pytest.raises(KeyboardInterrupt):
        trainer.train()
    assert not (out / "test.json").exists()
    assert main(["train", "--resume", str(out), "--quiet"]) == 0
    assert metrics_without_wall(out) == metrics_without_wall(reference)


@pytest.mark.parametrize("algo", ["lrgp", "rcrl"])
def test_evaluation_cadence_never_changes_training(tmp_path, algo):
    """Tests draw from their own stream (LRGP's and RCRL's noisy re-proposals included)."""
    often = train(tmp_path, "often", algo=algo, env="FourRooms-5x5", episodes=100)
    rare = train(
        tmp_path,
        "rare",
        algo=algo,
        env="FourRooms-5x5",
        episodes=100,
        extra=["--set", "protocol.eval_every=50", "--set", "protocol.checkpoint_every=50"],
    )
    a, b = (json.loads((r / "test.json").read_text()) for r in (often, rare))
    a.pop("success_last_500_eval"), b.pop("success_last_500_eval")
    assert outcome(a) == outcome(b)
