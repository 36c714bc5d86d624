"""The hierarchical algorithms end to end: real learning runs, and exact resume."""

from __future__ import annotations

import json

import pytest
from helpers import metrics_without_wall, outcome, stop_at, train

from subgoal.cli import main
from subgoal.experiments.reports.plots import read_metrics
from subgoal.experiments.runs.trainer import Trainer
from subgoal.experiments.setup import resolve_config


def test_lrgp_learns_empty_5x5(tmp_path):
    """A real learning run: fixed seed, 300 episodes, greedy test success >= 0.8 (measured 0.94 at 300)."""
    run = train(tmp_path, "lrgp", algo="lrgp", episodes=300, extra=["--set", "protocol.test_episodes=200"])
    result = json.loads((run / "test.json").read_text())
    assert result["success_rate"] >= 0.8
    assert result["subgoals_per_episode"] > 0 and 0 < result["low_success"] <= 1


# Real learning runs, seed 0, 200-episode tests, with today's defaults. The bars leave a margin for
# floating-point differences between machines, not for a worse agent: 0.08 below the measured
# success, about 0.1 above the measured steps / optimal.
RCVL_LEARNS = [
    # FourRooms 9x9 ("10x10"), measured 2026-12-16 (session 7): success 0.93, steps / optimal 1.241;
    # 2026-12-17 (session 13, the same at the session's first commit): 0.92, 1.218
    ("FourRooms-10x10", 700, 0.85, 1.35),
    # a generated world, 74 cells, longest shortest path 30, H_h 17 and RCVL's long-world keys by the size
    # rule (memory search, step tiebreak margin 4, loop breaking and low-level loop breaking at test, a
    # hindsight window of 16, a low-level discount of 0.98); measured 2026-12-17 (session 15): 1.000, 1.045
    # (undiscounted, session 14: 1.000, 1.044; without the low-level loop breaking 1.000, 1.127, without
    # the window 1.000, 1.207; without any of them, session 12: 0.88, 1.595)
    ("BraidMaze-11x11-s0", 1000, 0.92, 1.23),
]


@pytest.mark.parametrize("env,episodes,success,steps_over_optimal", RCVL_LEARNS)
def test_rcvl_learns(tmp_path, env, episodes, success, steps_over_optimal):
    run = train(
        tmp_path, "rcvl", algo="rcvl", env=env, episodes=episodes, extra=["--set", "protocol.test_episodes=200"]
    )
    result = json.loads((run / "test.json").read_text())
    assert result["success_rate"] >= success
    assert result["steps_over_optimal"] <= steps_over_optimal
    vicinity = read_metrics(run)["vicinity_mean_size"]  # diagnostics.csv, one row an evaluation
    assert len(vicinity) == episodes // 25 and vicinity[-1] > vicinity[0] > 0  # the memory fills as it trains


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
                "checkpoint_seconds": 0,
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
