"""Fault injection: SIGKILL at random moments of a training run, of its resume and of a study,
and two writers at once. Every case ends in the uninterrupted run's exact results or in a clean
refusal (docs/reliability.md)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import cli_process, metrics_without_wall, train, train_argv

from subgoal.cli import main
from subgoal.experiments.runs.checkpoint import latest_checkpoint
from subgoal.experiments.runs.rundir import RunBusyError, RunLock

EPISODES = 150


def train_process(out: Path, episodes: int = EPISODES, seed: int = 0) -> list[str]:
    return cli_process(train_argv(out, episodes=episodes, seed=seed))


def start(argv: list[str], **kwargs) -> subprocess.Popen:
    return subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, **kwargs)


def wait_for(predicate, timeout: float = 60.0) -> None:
    deadline = time.time() + timeout
    while not predicate():
        assert time.time() < deadline, "timed out waiting"
        time.sleep(0.02)


def has_checkpoint(run: Path, at_least: int = 25) -> bool:
    try:
        ckpt = latest_checkpoint(run / "checkpoints")
    except Exception:
        return False
    return ckpt is not None and int(ckpt.name[3:]) >= at_least


def lock_is_free(run: Path) -> bool:
    try:
        RunLock(run).release()
    except RunBusyError:
        return False
    return True


def results_equal(a: Path, b: Path) -> bool:
    ta, tb = (json.loads((r / "test.json").read_text()) for r in (a, b))
    same = all(ta[k] == tb[k] for k in ("success_rate", "mean_steps", "episodes_trained", "env_steps"))
    return same and metrics_without_wall(a) == metrics_without_wall(b)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    return train(tmp_path_factory.mktemp("ref"), "ref", episodes=EPISODES)


@pytest.mark.parametrize("kill_seed", [0, 1, 2])
def test_sigkill_of_train_and_of_its_resume_at_random_moments(tmp_path, reference, kill_seed):
    delays = np.random.default_rng(kill_seed).uniform(0.5, 4.0, size=2)
    run = tmp_path / "run"
    resume = cli_process(["train", "--resume", str(run)])
    for argv, delay in ((train_process(run), delays[0]), (resume, delays[1])):
        proc = start(argv)
        time.sleep(delay)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    if (run / "test.json").is_file():  # both kills came after the end: still a complete run
        assert results_equal(run, reference)
        return
    code = main(["train", "--resume", str(run), "--quiet"]) if (run / "config.yaml").is_file() else None
    if code is None:  # killed before it wrote its configuration: a fresh start is the recovery
        assert main([*train_argv(run, episodes=EPISODES), "--overwrite"]) == 0
    else:
        assert code == 0
    assert results_equal(run, reference)


def test_a_second_writer_is_refused_and_a_dead_writers_lock_is_not(tmp_path, reference, capsys):
    run = tmp_path / "run"
    first = start(train_process(run, episodes=3000))
    try:
        wait_for(lambda: has_checkpoint(run))
        for argv in (train_argv(run, episodes=EPISODES, seed=1), ["train", "--resume", str(run)]):
            assert main(argv) == 2
            assert "in use by another process" in capsys.readouterr().err
    finally:
        first.send_signal(signal.SIGKILL)
        first.wait()
    config = (run / "config.yaml").read_text()
    assert "seed: 0" in config  # the refused writer changed nothing
    assert lock_is_free(run)  # the kernel dropped the dead process's lock


def study_file(tmp_path: Path, episodes: int) -> Path:
    path = tmp_path / "tiny.yaml"
    path.write_text(
        "name: tiny\nalgos: [ddqn-her]\nenvs: [Empty-5x5]\nseeds: 2\n"
        f"episodes: {episodes}\nset: {{protocol.eval_every: 25, protocol.eval_episodes: 20, "
        "protocol.test_episodes: 50, protocol.checkpoint_every: 25, protocol.checkpoint_seconds: 0}\n"
    )
    return path


@pytest.mark.parametrize("how", ["SIGKILL", "SIGTERM", "SIGINT"])
def test_a_stopped_study_stops_its_workers_at_once(tmp_path, how):
    spec = study_file(tmp_path, episodes=3000)
    out = tmp_path / "study"
    argv = cli_process(["study", str(spec), "--out", str(out), "--workers", "1"])
    proc = start(argv, start_new_session=True)
    first = out / "trials" / "ddqn-her-Empty-5x5-s0"
    second = out / "trials" / "ddqn-her-Empty-5x5-s1"
    wait_for(lambda: has_checkpoint(first))
    if how == "SIGINT":  # Ctrl-C at a terminal: the whole foreground group gets it
        os.killpg(proc.pid, signal.SIGINT)
    else:
        proc.send_signal(getattr(signal, how))
    assert proc.wait(timeout=30) != 0
    wait_for(lambda: lock_is_free(first), timeout=15)  # the worker is gone with its parent
    assert not (first / "test.json").exists()
    assert not second.exists(), "the next queued trial started after the study was stopped"
    episode = int(latest_checkpoint(first / "checkpoints").name[3:])
    time.sleep(0.5)
    assert int(latest_checkpoint(first / "checkpoints").name[3:]) == episode, "an orphaned worker trains on"


@pytest.fixture(scope="module")
def reference_study(tmp_path_factory):
    folder = tmp_path_factory.mktemp("study-ref")
    assert main(["study", str(study_file(folder, episodes=EPISODES)), "--out", str(folder / "study")]) == 0
    return folder / "study"


@pytest.mark.parametrize("kill_seed", [0, 1])
def test_a_study_killed_at_a_random_moment_reruns_to_the_same_results(tmp_path, reference_study, kill_seed):
    spec = study_file(tmp_path, episodes=EPISODES)
    out = tmp_path / "study"
    proc = start(cli_process(["study", str(spec), "--out", str(out), "--workers", "1"]))
    time.sleep(np.random.default_rng(kill_seed).uniform(2.0, 12.0))
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    trials = sorted(p.name for p in (reference_study / "trials").iterdir())
    for name in trials:
        if (out / "trials" / name).is_dir():
            wait_for(lambda name=name: lock_is_free(out / "trials" / name), timeout=15)
    assert main(["study", str(spec), "--out", str(out), "--workers", "1"]) == 0
    for name in trials:
        assert results_equal(out / "trials" / name, reference_study / "trials" / name), name
