"""Bad input and faults, second round: studies that stay in their folder and never merge two
trials, inputs bounded before they are read, validated checkpoints, logs that a resume restores
exactly, and writes that never follow a planted link (docs/reliability.md)."""

from __future__ import annotations

import csv
import errno
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from helpers import train, train_argv

from subgoal.cli import main
from subgoal.errors import UsageError
from subgoal.experiments.studies.spec import load_study, parse_study

ROOT = Path(__file__).resolve().parents[1]


def one_line_error(capsys, argv, status=2) -> str:
    assert main(argv) == status
    err = capsys.readouterr().err.strip()
    assert err and "\n" not in err and "Traceback" not in err, err
    return err


def study_file(tmp_path, name="s.yaml", **spec) -> Path:
    base = {"name": "tiny", "algos": ["ddqn-her"], "envs": ["Empty-5x5"], "seeds": 1, "episodes": 25}
    path = tmp_path / name
    path.write_text(yaml.safe_dump({**base, **spec}))
    return path


def study_argv(path: Path, out: Path) -> list[str]:
    return ["study", str(path), "--out", str(out), "--workers", "1"]


# --- studies ---------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["/an/absolute/dir", "../../x", "", ".", "a/b", 7, [1, 2], None])
def test_a_study_name_is_one_safe_folder_name(tmp_path, name):
    spec = {"name": name, "algos": ["ddqn"], "envs": ["Empty-5x5"]}
    with pytest.raises(UsageError, match="name"):
        parse_study(spec, "s.yaml")


def test_a_report_replaces_a_planted_link_and_leaves_its_target(tmp_path, capsys):
    out = tmp_path / "study"
    assert main(study_argv(study_file(tmp_path), out)) == 0
    target = tmp_path / "precious.md"
    target.write_text("mine")
    (out / "report.md").unlink()
    (out / "report.md").symlink_to(target)
    assert main(["report", str(out)]) == 0
    assert target.read_text() == "mine" and not (out / "report.md").is_symlink()


def test_trials_whose_names_collide_are_refused(tmp_path):
    for folder in ("a", "b"):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "map.txt").write_text("....\n....\n")
    maps = [str(tmp_path / "a" / "map.txt"), str(tmp_path / "b" / "map.txt")]
    with pytest.raises(UsageError, match="two trials would be named"):
        load_study(study_file(tmp_path, envs=maps))
    with pytest.raises(UsageError, match="two trials would be named"):
        load_study(study_file(tmp_path, grid={"agent.q.lr": [1.0, "1.0"]}))
    with pytest.raises(UsageError, match="given twice"):
        load_study(study_file(tmp_path, grid=[{"agent.q.lr": 0.001}, {"agent.q.lr": 0.001}]))


def test_a_trial_directory_holding_another_run_is_not_taken_for_the_trial(tmp_path, capsys):
    out = tmp_path / "study"
    assert main(study_argv(study_file(tmp_path), out)) == 0
    other = study_file(tmp_path, "t.yaml", grid={"agent.q.lr": [0.01]})
    trial = out / "trials" / "ddqn-her-Empty-5x5-s0"
    (trial / "test.json").unlink()  # interrupted, as it were, then the study file changed its value
    spec = yaml.safe_load(other.read_text())
    spec.pop("grid")
    spec["set"] = {"agent.q.lr": 0.01}
    other.write_text(yaml.safe_dump(spec))
    (out / "study.yaml").unlink()
    assert main(study_argv(other, out)) == 1
    assert "another configuration" in capsys.readouterr().out
    assert not (trial / "test.json").is_file()  # left alone, not resumed under the new values


# --- inputs read with a bound --------------------------------------------------------------
@pytest.mark.parametrize("kind", ["zero", "fifo", "large"])
def test_maps_and_configs_are_regular_files_read_with_a_bound(tmp_path, capsys, kind):
    path = tmp_path / "input.txt"
    if kind == "zero":
        path.symlink_to("/dev/zero")
    elif kind == "fifo":
        os.mkfifo(path)
    else:
        path.write_text("#" * (65 * 2**20))
    tic = time.monotonic()
    err = one_line_error(capsys, ["oracle", str(path)])
    assert "regular file" in err or "larger than" in err
    yaml_path = tmp_path / "config.yaml"
    yaml_path.symlink_to(path)
    err = one_line_error(capsys, ["train", "--algo", "ddqn", "--config", str(yaml_path), "--out", str(tmp_path / "r")])
    assert "regular file" in err or "larger than" in err
    assert time.monotonic() - tic < 10


def test_a_map_with_a_byte_order_mark_is_a_map(tmp_path, capsys):
    path = tmp_path / "bom.txt"
    path.write_bytes("\ufeff.....\n.....\n".encode())
    assert main(["oracle", str(path)]) == 0


@pytest.mark.parametrize("size", ["99999x99999", "9999x9999"])
def test_a_huge_maze_is_refused_from_its_size_before_it_is_generated(capsys, size):
    tic = time.monotonic()
    assert "rooms" in one_line_error(capsys, ["oracle", f"Maze-{size}-s1"])
    assert time.monotonic() - tic < 5


def test_huge_networks_are_refused_before_torch_allocates_them(tmp_path, capsys):
    argv = ["train", "--algo", "rcvl", "--out", str(tmp_path / "r"), "--set", "agent.low.hidden=[100000,100000]"]
    assert "weights" in one_line_error(capsys, argv)


@pytest.mark.parametrize("value", ["inf", "abc", "0", "-5", "nan"])
def test_the_memory_limit_variable_is_validated(monkeypatch, capsys, value):
    monkeypatch.setenv("SUBGOAL_MEMORY_LIMIT", value)
    assert "SUBGOAL_MEMORY_LIMIT" in one_line_error(capsys, ["oracle", "Empty-5x5"])


def test_a_test_too_large_for_memory_is_refused_by_estimate(tmp_path, capsys):
    run = train(tmp_path, "run", episodes=25)
    assert "episodes would hold" in one_line_error(capsys, ["eval", str(run), "--episodes", "100000000"])


def test_duplicate_yaml_keys_are_refused_naming_key_and_line(tmp_path, capsys):
    config = tmp_path / "c.yaml"
    config.write_text("agent:\n  q:\n    lr: 0.001\n    lr: 0.01\n")
    err = one_line_error(capsys, ["train", "--algo", "ddqn", "--config", str(config), "--out", str(tmp_path / "r")])
    assert "'lr' appears twice (line 4)" in err
    study = tmp_path / "s.yaml"
    study.write_text("name: a\nalgos: [ddqn]\nenvs: [Empty-5x5]\nname: b\n")
    assert "'name' appears twice" in one_line_error(capsys, ["study", str(study), "--status"])


def test_a_test_beyond_the_last_episode_is_refused(tmp_path, capsys):
    argv = train_argv(tmp_path / "r", episodes=50, extra=["--set", "protocol.test_at=[100]"])
    assert "never run" in one_line_error(capsys, argv)


@pytest.mark.parametrize("command", ["eval", "render"])
def test_a_negative_seed_is_named(tmp_path, capsys, command):
    run = train(tmp_path, "run", episodes=25)
    err = one_line_error(capsys, [command, str(run), "--seed", "-1", *(["--out", str(tmp_path / "o")])])
    assert "seed" in err and "-1" in err


def test_a_negative_seed_through_the_api_is_named(tmp_path):
    import subgoal

    run = subgoal.load(train(tmp_path, "run", episodes=25))
    with pytest.raises(UsageError, match="seed"):
        run.evaluate(episodes=5, seed=-1)


# --- checkpoints and resume ----------------------------------------------------------------
def _state_json(run: Path) -> Path:
    return next((run / "checkpoints").glob("ep-*")) / "state.json"


@pytest.mark.parametrize(
    "damage",
    [
        lambda meta: meta["state"].pop("env_steps"),
        lambda meta: meta["state"].update(wall_seconds={"a": 1}),
        lambda meta: meta["state"].update(env_steps=-3),
        lambda meta: meta.update(episode="25"),
        lambda meta: meta.update(state=[1, 2]),
        lambda meta: meta["state"].update(resumes="twice"),
        lambda meta: meta["state"].update(resumes=[{"episode": "25", "env_steps": 9, "machine": "m"}]),
    ],
)
def test_every_field_of_a_checkpoints_state_is_validated(tmp_path, capsys, damage):
    run = train(tmp_path, "run", episodes=25)
    (run / "test.json").unlink()
    path = _state_json(run)
    meta = json.loads(path.read_text())
    damage(meta)
    path.write_text(json.dumps(meta))
    assert "checkpoint" in one_line_error(capsys, ["train", "--resume", str(run)])


@pytest.mark.parametrize("which", ["state", "test"])
def test_deeply_nested_json_is_one_line(tmp_path, capsys, which):
    run = train(tmp_path, "run", episodes=25)
    deep = "[" * 100_000 + "]" * 100_000
    if which == "state":
        (run / "test.json").unlink()
        _state_json(run).write_text(deep)
        one_line_error(capsys, ["train", "--resume", str(run)])
    else:
        (run / "test.json").write_text(deep)
        one_line_error(capsys, ["report", str(run)])


def test_a_checkpoint_of_other_shapes_names_the_tensor_and_both_shapes(tmp_path, capsys):
    run = train(tmp_path, "run", algo="ddqn", episodes=25)
    (run / "test.json").unlink()
    config = run / "config.yaml"
    config.write_text(config.read_text().replace("    - 128\n", "    - 64\n", 1))
    err = one_line_error(capsys, ["eval", str(run)])
    assert "has shape [" in err and "in the checkpoint and [" in err


def _rows(path: Path) -> list[dict]:
    return list(csv.DictReader(path.open()))


@pytest.mark.parametrize("damage", ["torn", "empty", "short", "later"])
def test_resume_restores_the_logs_its_checkpoint_vouches_for(tmp_path, damage):
    extra = ["--set", "protocol.checkpoint_every=50"]
    whole = train(tmp_path, "whole", episodes=100, extra=extra)
    run = train(tmp_path, "cut", episodes=50, extra=extra)
    metrics = run / "metrics.csv"
    (run / "test.json").unlink()
    text = metrics.read_text()
    if damage == "torn":
        metrics.write_text(text.rstrip("\n").rsplit(",", 3)[0] + "\n")
    elif damage == "empty":
        metrics.write_text("")
    elif damage == "short":
        metrics.write_text("".join(text.splitlines(keepends=True)[:2]))
    else:  # rows an interrupted run wrote after its checkpoint
        metrics.write_text(text + text.splitlines(keepends=True)[-1].replace("50,", "75,", 1))
    config = run / "config.yaml"
    config.write_text(config.read_text().replace("episodes: 50", "episodes: 100"))
    assert main(["train", "--resume", str(run), "--quiet"]) == 0
    strip = [{k: v for k, v in r.items() if k != "wall_seconds"} for r in _rows(metrics)]
    assert strip == [{k: v for k, v in r.items() if k != "wall_seconds"} for r in _rows(whole / "metrics.csv")]
    test, expected = (json.loads((r / "test.json").read_text()) for r in (run, whole))
    assert test["success_last_500_eval"] == expected["success_last_500_eval"]


def test_run_files_are_never_written_through_a_planted_link(tmp_path, capsys):
    run = train(tmp_path, "run", episodes=25)
    (run / "test.json").unlink()
    target = tmp_path / "precious.csv"
    target.write_text("mine")
    (run / "metrics.csv").unlink()
    (run / "metrics.csv").symlink_to(target)
    config = run / "config.yaml"
    config.write_text(config.read_text().replace("episodes: 25", "episodes: 50"))
    main(["train", "--resume", str(run), "--quiet"])
    capsys.readouterr()
    assert target.read_text() == "mine"


def test_a_failing_trial_replaces_a_planted_error_link(tmp_path, monkeypatch):
    from subgoal.experiments.studies.executors import run_trial, trial_dir
    from subgoal.experiments.studies.spec import load_study

    study = load_study(study_file(tmp_path))
    trial = study.trials[0]
    path = trial_dir(tmp_path / "out", trial)
    path.mkdir(parents=True)
    target = tmp_path / "precious.txt"
    target.write_text("mine")
    (path / "error.txt").symlink_to(target)

    def fail(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr("subgoal.experiments.runs.trainer.Trainer.create", fail)
    from dataclasses import asdict

    assert run_trial(asdict(trial), str(path))["status"] == "failed"
    assert target.read_text() == "mine" and "boom" in (path / "error.txt").read_text()


def test_a_full_disk_under_tensorboard_is_one_line_naming_the_folder(tmp_path, capsys, monkeypatch):
    from tensorboard.summary.writer import record_writer

    def full(self, data):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(record_writer.RecordWriter, "write", full)
    out = tmp_path / "r"
    err = one_line_error(capsys, train_argv(out, episodes=100), status=1)
    assert "No space left" in err and str(out) in err


# --- archiving and adopting are atomic --------------------------------------------------------
def test_an_archive_killed_half_way_is_never_taken_for_a_finished_one(tmp_path):
    work = tmp_path / "work"
    (work / "scripts").mkdir(parents=True)
    (work / "scripts" / "archive.sh").write_text((ROOT / "scripts" / "archive.sh").read_text())
    assert main(train_argv(work / "runs" / "demo" / "r", episodes=25)) == 0
    fake_bin = tmp_path / "bin"
    fake_bin.mkdir()
    # a cp that dies after the first file it copies, as a kill between two copies would
    once = tmp_path / ".cp-once"
    (fake_bin / "cp").write_text(f'#!/bin/sh\n/bin/cp "$@" && [ -f {once} ] || {{ touch {once}; exit 9; }}\n')
    (fake_bin / "cp").chmod(0o755)
    env = {**os.environ, "PATH": f"{fake_bin}:{os.environ['PATH']}"}
    assert subprocess.run(["bash", "scripts/archive.sh"], cwd=work, env=env, capture_output=True).returncode != 0
    assert not (work / "results" / "runs" / "demo" / "r").exists()
    done = subprocess.run(["bash", "scripts/archive.sh"], cwd=work, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    archived = work / "results" / "runs" / "demo" / "r"
    assert sorted(p.name for p in archived.iterdir()) == ["config.yaml", "diagnostics.csv", "metrics.csv", "test.json"]


def test_an_adoption_killed_half_way_leaves_no_half_trial(tmp_path, monkeypatch, capsys):
    from subgoal.experiments.studies import adopt

    source = train(tmp_path, "long", episodes=50, extra=["--set", "protocol.test_at=[25]"])
    protocol = {"protocol.eval_every": 25, "protocol.eval_episodes": 20, "protocol.test_episodes": 50}
    study = study_file(tmp_path, episodes=25, set={**protocol, "protocol.checkpoint_every": 25})
    out = tmp_path / "study"
    real = adopt.atomic_write_json

    def killed(path, obj):
        if path.name == "test.json":
            raise KeyboardInterrupt
        real(path, obj)

    monkeypatch.setattr(adopt, "atomic_write_json", killed)
    assert main([*study_argv(study, out), "--adopt", str(source)]) == 130
    monkeypatch.undo()
    trial = out / "trials" / "ddqn-her-Empty-5x5-s0"
    assert not trial.exists()
    assert main([*study_argv(study, out), "--adopt", str(source)]) == 0
    assert (trial / "adopted.json").is_file()


# --- Ray ----------------------------------------------------------------------------------------
def _alive(pid: int) -> bool:
    from subgoal.processes import _proc_stat

    stat = Path(f"/proc/{pid}/stat")
    return _proc_stat(pid) is not None and " Z " not in stat.read_text()


@pytest.mark.skipif(os.environ.get("SUBGOAL_SKIP_RAY") == "1", reason="Ray start-up is slow")
def test_a_killed_study_takes_its_local_ray_with_it(tmp_path):
    pytest.importorskip("ray")
    from subgoal.processes import descendants

    study = study_file(tmp_path, episodes=2000)
    argv = [sys.executable, "-m", "subgoal.cli", "study", str(study), "--out", str(tmp_path / "o"), "--backend", "ray"]
    process = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline, services = time.monotonic() + 90, {}
    while time.monotonic() < deadline and not (tmp_path / "o" / "trials").is_dir():
        services = descendants(process.pid) or services
        time.sleep(0.5)
    services = descendants(process.pid) or services
    assert services, "the study started no Ray processes"
    process.kill()
    process.wait()
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and any(_alive(pid) for pid in services):
        time.sleep(0.5)
    assert [pid for pid in services if _alive(pid)] == []
