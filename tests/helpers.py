"""Shared helpers of the tests: a fast protocol and a CLI training call."""

from __future__ import annotations

import csv
from pathlib import Path

from subgoal.cli import main

FAST = [
    "--set",
    "protocol.eval_every=25",
    "--set",
    "protocol.eval_episodes=20",
    "--set",
    "protocol.test_episodes=50",
    "--set",
    "protocol.checkpoint_every=25",
    "--quiet",
]


def metrics_without_wall(run: Path) -> list[dict]:
    rows = list(csv.DictReader((run / "metrics.csv").open()))
    for r in rows:
        r.pop("wall_seconds")
    return rows


def train(tmp_path, name, algo="ddqn-her", env="Empty-5x5", episodes=100, seed=0, extra=()):
    out = tmp_path / name
    code = main(
        [
            "train",
            "--algo",
            algo,
            "--env",
            env,
            "--episodes",
            str(episodes),
            "--seed",
            str(seed),
            "--out",
            str(out),
            *FAST,
            *extra,
        ]
    )
    assert code == 0
    return out
