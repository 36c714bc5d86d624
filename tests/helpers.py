"""Shared helpers of the tests: a fast protocol and a CLI training call."""

from __future__ import annotations

import csv
import sys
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
    "--set",
    "protocol.checkpoint_seconds=0",
    "--quiet",
]


def outcome(test: dict) -> dict:
    """A test.json without what the machine, its load and the run's interruptions decide: timings,
    the machine, peak memory, the record of resumes."""
    return {k: v for k, v in test.items() if "wall" not in k and k not in ("machine", "peak_rss_mb", "resumes")}


def metrics_without_wall(run: Path) -> list[dict]:
    rows = list(csv.DictReader((run / "metrics.csv").open()))
    for r in rows:
        r.pop("wall_seconds")
    return rows


def train_argv(out: Path, algo="ddqn-her", env="Empty-5x5", episodes=100, seed=0, extra=()) -> list[str]:
    """The arguments of ``subgoal train`` with the fast protocol."""
    argv = ["train", "--algo", algo, "--env", env, "--episodes", str(episodes), "--seed", str(seed)]
    return [*argv, "--out", str(out), *FAST, *extra]


def cli_process(argv: list[str]) -> list[str]:
    """The same command line in a process of its own."""
    return [sys.executable, "-m", "subgoal.cli", *argv]


def train(tmp_path, name, algo="ddqn-her", env="Empty-5x5", episodes=100, seed=0, extra=()):
    out = tmp_path / name
    assert main(train_argv(out, algo, env, episodes, seed, extra)) == 0
    return out


def stop_at(trainer, episode: int, monkeypatch) -> None:
    """Make ``trainer`` raise KeyboardInterrupt as training episode ``episode`` begins (Ctrl-C)."""
    original = trainer.algo.train_episode

    def interrupted(k):
        if k == episode:
            raise KeyboardInterrupt
        return original(k)

    monkeypatch.setattr(trainer.algo, "train_episode", interrupted)
