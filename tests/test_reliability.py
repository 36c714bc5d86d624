"""Bad input and faults: each case ends in one clear line and a non-zero status, or in a run that
is exactly what it should be; nothing the user wrote is lost (docs/reliability.md)."""

from __future__ import annotations

import json
import os
import shutil
import time

import numpy as np
import pytest
import torch
from helpers import FAST, metrics_without_wall, stop_at, train, train_argv

from subgoal.cli import main
from subgoal.errors import CheckpointError, TrainingDiverged, UsageError
from subgoal.experiments.config import load_yaml, parse_set
from subgoal.experiments.reports.tables import sample_efficiency
from subgoal.experiments.runs.checkpoint import latest_checkpoint, load_checkpoint
from subgoal.experiments.runs.trainer import METRIC_COLUMNS, Trainer
from subgoal.experiments.setup import resolve_config
from subgoal.experiments.studies.spec import parse_study
from subgoal.worlds import GridEnv, Oracle, World, resolve_layout


def one_line_error(capsys, argv, status=2) -> str:
    assert main(argv) == status
    err = capsys.readouterr().err.strip()
    assert err and "\n" not in err and "Traceback" not in err, err
    return err


FAST_SETS = [item for item in FAST if "=" in item]


def fast_train(out, *extra, algo="ddqn-her", episodes=50):
    return train_argv(out, algo=algo, episodes=episodes, extra=extra)


# 1 ---------------------------------------------------------------------------------------------
def test_overwrite_replaces_only_a_marked_run_and_only_its_files(tmp_path, capsys):
    d = tmp_path / "d"
    d.mkdir()
    (d / "notes.txt").write_text("x")
    (d / "config.yaml").write_text("a: 1\n")
    assert "not a run that subgoal wrote" in one_line_error(capsys, fast_train(d, "--overwrite", algo="ddqn"))
    assert (d / "notes.txt").read_text() == "x" and (d / "config.yaml").read_text() == "a: 1\n"

    run = train(tmp_path, "run", episodes=25)
    (run / "notes.txt").write_text("mine")
    for written_later in ("options.json", "test-edges=oracle.json"):  # a study's tests after training
        (run / written_later).write_text("{}")
    assert main(fast_train(run, "--overwrite", algo="ddqn", episodes=25)) == 0
    assert (run / "notes.txt").read_text() == "mine"
    assert not (run / "options.json").exists() and not (run / "test-edges=oracle.json").exists()
    assert json.loads((run / "test.json").read_text())["algo"] == "ddqn"

    # a run killed after its marker and before its configuration never began: it is simply started
    for path in run.iterdir():
        if path.name not in ("subgoal-run.json", "notes.txt"):
            shutil.rmtree(path) if path.is_dir() else path.unlink()
    assert main(fast_train(run, episodes=25)) == 0 and (run / "notes.txt").read_text() == "mine"

    # killed while it wrote its marker (SIGKILL between the temporary and the rename): it never began
    # either, and the half-written files go; someone else's dotfile makes the folder not ours
    killed = tmp_path / "killed"
    killed.mkdir()
    (killed / ".lock").write_text("123\n")
    (killed / ".subgoal-run.json.k2x9_q0a.tmp").write_text("")
    assert main(fast_train(killed, episodes=25)) == 0
    assert sorted(p.name for p in killed.glob(".*.tmp")) == []
    (killed / ".config.yaml.a1b2c3d4.tmp").write_text("half")
    (killed / ".env.tmp").write_text("theirs")
    assert main(fast_train(killed, "--overwrite", episodes=25)) == 0
    assert [p.name for p in killed.glob(".*.tmp")] == [".env.tmp"]
    shutil.rmtree(killed)
    killed.mkdir()
    (killed / ".subgoal-run.json.k2x9_q0a.tmp").write_text("")
    (killed / ".notes.txt.a1b2c3d4.tmp").write_text("theirs")
    assert "not a run that subgoal wrote" in one_line_error(capsys, fast_train(killed, episodes=25))

    # replacing a run on one map by a run on another: the new run has the new map, not the old copy
    for name, text in (("a.txt", ".....\n.....\n"), ("b.txt", "......\n......\n")):
        (tmp_path / name).write_text(text)
    maps = tmp_path / "maps"
    assert main(train_argv(maps, env=str(tmp_path / "a.txt"), episodes=25)) == 0
    assert main(train_argv(maps, env=str(tmp_path / "b.txt"), episodes=25, extra=["--overwrite"])) == 0
    assert (maps / "map.txt").read_text() == (tmp_path / "b.txt").read_text()


# 4 ---------------------------------------------------------------------------------------------
def test_a_run_keeps_its_own_map_and_resumes_from_any_directory(tmp_path, monkeypatch, capsys):
    maps = tmp_path / "maps"
    maps.mkdir()
    (maps / "room.txt").write_text(".....\n.#...\n.....\n...#.\n.....\n")
    monkeypatch.chdir(tmp_path)
    cfg = resolve_config("ddqn-her", env="maps/room.txt", overrides=parse_set([*FAST_SETS, "protocol.episodes=75"]))
    trainer = Trainer.create(cfg, tmp_path / "run", quiet=True)
    stop_at(trainer, 60, monkeypatch)
    with pytest.raises(KeyboardInterrupt):
        trainer.train()
    sha = trainer.world.layout.sha256()
    (maps / "room.txt").write_text(".....\n.....\n.....\n.....\n.....\n")  # a wall moved after the run began
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    resumed = Trainer.resume(tmp_path / "run", quiet=True)
    assert resumed.world.layout.sha256() == sha and resumed.episode == 50
    resumed.release()
    (tmp_path / "run" / "map.txt").write_text(".....\n.....\n.....\n.....\n.....\n")  # the run's own copy edited
    assert "the world's map" in one_line_error(capsys, ["eval", str(tmp_path / "run"), "--episodes", "5"])


# 5, 15, 17 -----------------------------------------------------------------------------------
def test_zero_episodes_empty_grids_and_negative_seeds_are_refused(tmp_path, capsys):
    assert "episodes must be positive" in one_line_error(capsys, fast_train(tmp_path / "a", episodes=0))
    assert not (tmp_path / "a").exists()
    run = train(tmp_path, "r", episodes=25)
    assert "episodes must be positive" in one_line_error(capsys, ["eval", str(run), "--episodes", "0"])
    assert "seed" in one_line_error(capsys, fast_train(tmp_path / "b", "--seed", "-1"))
    base = {"name": "s", "algos": ["ddqn"], "envs": ["Empty-5x5"]}
    for bad, match in (
        ({"episodes": 0}, "episodes must be a positive integer"),
        ({"grid": []}, "'grid' is empty"),
        ({"grid": {}}, "'grid' is empty"),
        ({"seeds": [0, -1]}, "non-negative"),
    ):
        with pytest.raises(UsageError, match=match):
            parse_study({**base, **bad})


# 7 ---------------------------------------------------------------------------------------------
def test_yaml_alias_bombs_are_refused_quickly(tmp_path):
    lines = ["name: bomb", "algos: [ddqn]", "envs: [Empty-5x5]", 'a0: &a0 ["x","x","x","x","x","x","x","x","x"]']
    for level in range(1, 10):
        lines.append(f"a{level}: &a{level} [" + ",".join([f"*a{level - 1}"] * 9) + "]")
    path = tmp_path / "bomb.yaml"
    path.write_text("\n".join(lines) + "\n")
    assert path.stat().st_size < 1000
    tic = time.perf_counter()
    with pytest.raises(UsageError, match="expands to more than"):
        load_yaml(path)
    assert time.perf_counter() - tic < 5
    flow = "[&a0 [x,x,x,x,x,x,x,x,x]" + "".join(f", &a{k} [" + ",".join([f"*a{k - 1}"] * 9) + "]" for k in range(1, 10))
    with pytest.raises(UsageError, match="expands to more than"):
        parse_set([f"agent.q.hidden={flow}]"])


# 8, 9 ------------------------------------------------------------------------------------------
def test_a_world_too_large_is_refused_before_it_is_allocated(tmp_path, monkeypatch, capsys):
    big = tmp_path / "big.txt"
    big.write_text("\n".join(["." * 300] * 300) + "\n")
    monkeypatch.setenv("SUBGOAL_MEMORY_LIMIT", str(2**30))
    argv = ["train", "--algo", "rcvl", "--env", str(big), "--episodes", "1", "--out", str(tmp_path / "run")]
    assert "too large" in one_line_error(capsys, argv)
    assert not (tmp_path / "run").exists()
    monkeypatch.setenv("SUBGOAL_MEMORY_LIMIT", str(2**24))
    for argv in (["oracle", str(big)], ["render", str(big), "--out", str(tmp_path / "w.png")]):
        assert "too large" in one_line_error(capsys, argv)


def test_the_oracle_cache_is_bounded_and_still_exact():
    world = World(resolve_layout("FourRooms-15x15"))
    exact = Oracle(world)
    small = Oracle(world, cache_bytes=20 * world.n_poses * 4)
    rng = np.random.default_rng(0)
    for _ in range(10):
        starts = rng.integers(world.n_poses, size=15)
        assert np.array_equal(small.pose_distances(starts), exact.pose_distances(starts))
        assert small.cached_bytes <= 20 * world.n_poses * 4
    assert exact.cached_bytes > small.cached_bytes


# 10 --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("action", [-1, -3, 3, 99, 1.5, "0"])
def test_an_action_outside_the_action_space_is_a_value_error(action):
    env = GridEnv(resolve_layout("Empty-5x5"))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="not in the action space"):
        env.step(action)
    assert env.step(np.int64(2))[0]["state"].shape == (3,)


# 11, 18 ----------------------------------------------------------------------------------------
def test_a_lost_latest_falls_back_to_the_newest_complete_checkpoint(tmp_path, capsys):
    reference = train(tmp_path, "ref", episodes=75)
    run = train(tmp_path, "run", episodes=75)
    (run / "test.json").unlink()
    metrics = (run / "metrics.csv").read_text()
    (run / "checkpoints" / "LATEST").unlink()
    assert latest_checkpoint(run / "checkpoints").name == "ep-0000075"
    assert "newest complete checkpoint" in capsys.readouterr().err
    assert main(["train", "--resume", str(run), "--quiet"]) == 0
    assert (run / "metrics.csv").read_text() == metrics
    assert metrics_without_wall(run) == metrics_without_wall(reference)


def test_latest_may_not_point_outside_its_run(tmp_path):
    run = train(tmp_path, "run", episodes=25)
    other = train(tmp_path, "other", episodes=25)
    (run / "checkpoints" / "LATEST").write_text(f"../../{other.name}/checkpoints/ep-0000025\n")
    with pytest.raises(CheckpointError, match="not a checkpoint of this run"):
        latest_checkpoint(run / "checkpoints")


# 12, 13 ----------------------------------------------------------------------------------------
def test_numbers_as_people_write_them_and_non_finite_ones_refused(tmp_path):
    cfg = resolve_config("ddqn", overrides=parse_set(["agent.q.lr=1e-3", "agent.q.buffer_size=5e5"]))
    assert cfg.agent.q.lr == 0.001 and cfg.agent.q.buffer_size == 500_000
    path = tmp_path / "c.yaml"
    path.write_text("agent:\n  q:\n    lr: 3E-4\n")
    assert resolve_config("ddqn", files=[path]).agent.q.lr == 3e-4
    for value in (".inf", "-.inf", ".nan", "nan"):
        with pytest.raises(UsageError, match="finite|must be a number"):
            resolve_config("ddqn", overrides=parse_set([f"agent.q.lr={value}"]))
    with pytest.raises(UsageError, match="must be an integer"):
        resolve_config("ddqn", overrides=parse_set(["agent.q.buffer_size=2.5"]))


def test_a_diverged_run_stops_with_one_line_naming_the_episode(tmp_path, monkeypatch, capsys):
    cfg = resolve_config("ddqn-her", env="Empty-5x5", overrides=parse_set([*FAST_SETS, "protocol.episodes=50"]))
    trainer = Trainer.create(cfg, tmp_path / "run", quiet=True)
    original = trainer.algo.train_episode

    def poison(episode):
        if episode == 30:
            with torch.no_grad():
                next(trainer.algo.q.q.parameters()).fill_(float("nan"))
        return original(episode)

    monkeypatch.setattr(trainer.algo, "train_episode", poison)
    with pytest.raises(TrainingDiverged, match="by episode 50"):
        trainer.train()
    assert latest_checkpoint(tmp_path / "run" / "checkpoints").name == "ep-0000025"


# 14 --------------------------------------------------------------------------------------------
def test_malformed_checkpoints_and_unwritable_outputs_are_one_line(tmp_path, capsys):
    run = train(tmp_path, "run", episodes=25)
    ckpt = latest_checkpoint(run / "checkpoints")
    state = json.loads((ckpt / "state.json").read_text())
    cases = [
        ([1, 2], "not a subgoal checkpoint"),
        ({k: v for k, v in state.items() if k != "sha256"}, "lacks identity, sha256 or state"),
        ({**state, "state": {"algorithm": {"__tensor__": "t999"}}}, "cannot be read"),
    ]
    for content, match in cases:
        (ckpt / "state.json").write_text(json.dumps(content))
        with pytest.raises(CheckpointError, match=match):
            load_checkpoint(ckpt, {"algo": "ddqn-her"})
    (tmp_path / "file").write_text("x")
    assert "is a file" in one_line_error(capsys, fast_train(tmp_path / "file"))
    assert one_line_error(capsys, fast_train("/proc/1/subgoal-run"), status=2)
    huge = fast_train(tmp_path / "h", "--set", "agent.her.relabels=1000000000")
    assert "her.relabels" in one_line_error(capsys, huge)


# 16, 19, 20 ------------------------------------------------------------------------------------
def test_render_without_checkpoint_and_unreadable_files_name_themselves(tmp_path, capsys):
    cfg = resolve_config("ddqn-her", env="Empty-5x5")
    Trainer.create(cfg, tmp_path / "fresh", quiet=True).release()
    assert "no checkpoint yet" in one_line_error(capsys, ["render", str(tmp_path / "fresh")])
    bad = b"\xff\xfe\x00 not text"
    (tmp_path / "c.yaml").write_bytes(bad)
    assert "c.yaml" in one_line_error(capsys, fast_train(tmp_path / "x", "--config", str(tmp_path / "c.yaml")))
    (tmp_path / "m.txt").write_bytes(bad)
    assert "m.txt" in one_line_error(capsys, ["oracle", str(tmp_path / "m.txt")])
    run = train(tmp_path, "run", episodes=25)
    (run / "test.json").write_bytes(bad)
    assert "test.json" in one_line_error(capsys, ["report", str(run)])
    (run / "metrics.csv").write_bytes(bad)
    assert "metrics.csv" in one_line_error(capsys, ["plot", str(run), "--out", str(tmp_path / "p.png")])
    name = os.fsdecode(b"run-\xff")
    assert "UTF-8" in one_line_error(capsys, fast_train(tmp_path / name))
    assert not (tmp_path / name).exists()


# 21 --------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "flag", [["--preset", "thesis"], ["--out", "elsewhere"], ["--episodes", "99"], ["--overwrite"], ["--seed", "1"]]
)
def test_resume_refuses_options_it_cannot_honour(tmp_path, capsys, flag):
    run = tmp_path / "run"
    cfg = resolve_config("ddqn-her", env="Empty-5x5")
    Trainer.create(cfg, run, quiet=True).release()
    assert flag[0] in one_line_error(capsys, ["train", "--resume", str(run), *flag])


# 16 of the fidelity issue: the "stays >= 0.95" window compares exact fractions ---------------------
def test_sample_efficiency_counts_a_window_exactly_at_the_threshold(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    # 47.5 of 50 on average: the float mean of these ten is 0.9499999999999998
    at_threshold = [1.0, 0.92, 1.0, 1.0, 0.94, 0.92, 0.88, 0.96, 0.94, 0.94]
    assert np.mean(at_threshold) < 0.95
    rates = [0.0] * 5 + at_threshold
    cells = {
        "episode": lambda k, r: str((k + 1) * 50),
        "env_steps": lambda k, r: str((k + 1) * 1000),
        "success_rate": lambda k, r: str(r),
    }
    rows = [",".join(METRIC_COLUMNS)] + [
        ",".join(cells.get(c, lambda k, r: "")(k, r) for c in METRIC_COLUMNS) for k, r in enumerate(rates)
    ]
    (run / "metrics.csv").write_text("\n".join(rows) + "\n")
    first, stays = sample_efficiency(run, reach=0.9, stay=0.95)
    assert first == 300  # the first evaluation of 0.9 or more
    assert stays == 750  # the only full window at 0.95, the last, counts: it ends at episode 750
    assert sample_efficiency(run, reach=0.9, stay=0.95, unit="env_steps") == (6000, 15000)
