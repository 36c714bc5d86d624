"""The training harness: configuration, run directory, checkpoints, resume, CLI."""

from __future__ import annotations

import csv
import json
import signal
import subprocess
import time

import numpy as np
import pytest
from helpers import FAST, cli_process, metrics_without_wall, outcome, train, train_argv

from subgoal.cli import main
from subgoal.errors import CheckpointError, UsageError
from subgoal.experiments.config import parse_set
from subgoal.experiments.machine import machine
from subgoal.experiments.runs.checkpoint import latest_checkpoint, load_checkpoint
from subgoal.experiments.runs.trainer import RESULT_KEYS, Trainer
from subgoal.experiments.setup import resolve_config


def test_config_resolution_order_and_saved_config(tmp_path):
    extra = tmp_path / "extra.yaml"
    extra.write_text("agent:\n  q:\n    lr: 0.001\n    hidden: [64, 64]\nprotocol:\n  episodes: 77\n")
    cfg = resolve_config("ddqn-her", preset="thesis", files=[extra], overrides=parse_set(["agent.q.lr=0.002"]))
    assert cfg.agent.q.hidden == (64, 64)  # file over preset
    assert cfg.agent.q.lr == 0.002  # --set over file
    assert cfg.agent.q.encoding == "raw"  # from the thesis preset
    assert cfg.protocol.episodes == 77
    ddqn = resolve_config("ddqn")
    assert ddqn.agent.her.relabels == 0 and resolve_config("ddqn-her").agent.her.relabels == 1


@pytest.mark.parametrize(
    "sets,match",
    [
        (["agent.q.nope=1"], "unknown config key 'agent.q.nope'"),
        (["agent.q.batch_size=0"], "batch_size must be positive"),
        (["agent.epsilon.eps_max=2"], r"eps_max must lie in \[0, 1\]"),
        (["agent.q.hidden=12"], "must be a list"),
        (["protocol.eval_every=-5"], "eval_every must be positive"),
        (["protocol.checkpoint_seconds=-1"], "checkpoint_seconds must be >= 0"),
    ],
)
def test_invalid_config_is_refused(sets, match):
    with pytest.raises(UsageError, match=match):
        resolve_config("ddqn", overrides=parse_set(sets))


def test_same_seed_same_metrics_and_different_seed_differs(tmp_path):
    a = train(tmp_path, "a", episodes=75)
    b = train(tmp_path, "b", episodes=75)
    c = train(tmp_path, "c", episodes=75, seed=1)
    assert metrics_without_wall(a) == metrics_without_wall(b)
    assert metrics_without_wall(a) != metrics_without_wall(c)
    ta, tb = (json.loads((r / "test.json").read_text()) for r in (a, b))
    for key in RESULT_KEYS:
        assert key in ta
    assert outcome(ta) == outcome(tb)


def test_training_stops_at_the_first_interim_test_that_says_so_and_can_go_on(tmp_path):
    cfg = resolve_config(
        "ddqn-her",
        env="Empty-5x5",
        episodes=100,
        overrides=parse_set(
            [
                "protocol.eval_every=25",
                "protocol.checkpoint_every=100",
                "protocol.test_episodes=50",
                "protocol.test_at=[25,50,75]",
            ]
        ),
    )
    seen = []

    def solved(test: dict) -> bool:
        seen.append(test["episodes_trained"])
        return test["episodes_trained"] == 50

    out = tmp_path / "stopped"
    result = Trainer.create(cfg, out, quiet=True).train(stop_when=solved)
    assert seen == [25, 50] and result["episodes_trained"] == 50
    assert result == json.loads((out / "test-ep50.json").read_text())
    assert not (out / "test.json").exists()  # no final test: the run is not over
    assert latest_checkpoint(out / "checkpoints").name == "ep-0000050"  # it stops checkpointed
    assert Trainer.resume(out, quiet=True).train(stop_when=lambda t: t["episodes_trained"] == 75)
    final = Trainer.resume(out, quiet=True).train()
    assert final["episodes_trained"] == 100
    # the test says where the run was resumed, how far it had come and where each part ran
    assert [(r["episode"], r["machine"]) for r in final["resumes"]] == [(50, machine()), (75, machine())]
    assert 0 < final["resumes"][0]["env_steps"] < final["resumes"][1]["env_steps"] < final["env_steps"]


def test_an_uninterrupted_run_records_no_resumes(tmp_path):
    assert "resumes" not in json.loads((train(tmp_path, "r", episodes=25) / "test.json").read_text())


def test_checkpoint_round_trip_restores_the_agent(tmp_path):
    run = train(tmp_path, "r", episodes=50)
    t1 = Trainer.load(run)
    t2 = Trainer.load(run)
    assert t1.episode == 50
    r1 = t1.final_test(episodes=100, write=False)
    r2 = t2.final_test(episodes=100, write=False)
    assert r1["success_rate"] == r2["success_rate"] and r1["mean_steps"] == r2["mean_steps"]
    saved = json.loads((run / "test.json").read_text())
    again = t1.final_test(write=False)  # the same protocol as the stored final test
    assert again["success_rate"] == saved["success_rate"] and again["mean_steps"] == saved["mean_steps"]


def _record_checkpoints(monkeypatch) -> list[int]:
    """The episodes of the checkpoints the trainer writes from now on, in order."""
    from subgoal.experiments.runs import trainer

    episodes = []
    real = trainer.save_checkpoint

    def save(folder, episode, *args, **kwargs):
        episodes.append(episode)
        return real(folder, episode, *args, **kwargs)

    monkeypatch.setattr(trainer, "save_checkpoint", save)
    return episodes


@pytest.mark.parametrize("seconds,written", [(0, [25, 50, 75, 100]), (1e9, [100])])
def test_a_due_checkpoint_waits_for_checkpoint_seconds(tmp_path, monkeypatch, seconds, written):
    """Every checkpoint_every episodes one falls due, and is written once checkpoint_seconds have
    passed since the last; the last episode always is. The run itself is the same either way."""
    episodes = _record_checkpoints(monkeypatch)
    run = train(tmp_path, "r", episodes=100, extra=["--set", f"protocol.checkpoint_seconds={seconds}"])
    assert episodes == written
    reference = train(tmp_path, "reference", episodes=100)
    assert metrics_without_wall(run) == metrics_without_wall(reference)


def test_a_due_checkpoint_is_written_once_enough_time_has_passed(tmp_path, monkeypatch):
    """A clock that moves 25 s at every reading: at episode 25 only 25 s have passed since the run
    began (under 40: skipped), at 50 another 25 (written), at 75 25 since that one (skipped); the
    last episode is always written."""
    import types

    from subgoal.experiments.runs import trainer

    readings = iter(range(25, 10_000, 25))
    clock = types.SimpleNamespace(perf_counter=time.perf_counter, monotonic=lambda: next(readings))
    monkeypatch.setattr(trainer, "time", clock)
    episodes = _record_checkpoints(monkeypatch)
    train(tmp_path, "r", episodes=100, extra=["--set", "protocol.checkpoint_seconds=40"])
    assert episodes == [50, 100]


def test_resume_after_sigkill_matches_an_uninterrupted_run(tmp_path):
    reference = train(tmp_path, "ref", episodes=150)
    out = tmp_path / "killed"
    proc = subprocess.Popen(
        cli_process(train_argv(out, episodes=150)), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    deadline = time.time() + 120
    while time.time() < deadline:
        ckpt = latest_checkpoint(out / "checkpoints")
        if ckpt is not None and ckpt.name >= "ep-0000050":
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not (out / "test.json").exists(), "the run finished before it could be killed"
    assert main(["train", "--resume", str(out), "--quiet"]) == 0
    assert metrics_without_wall(out) == metrics_without_wall(reference)
    diagnostics = (out / "diagnostics.csv").read_text()
    assert diagnostics == (reference / "diagnostics.csv").read_text()  # rows after the checkpoint dropped
    assert diagnostics.splitlines()[0] == "episode,replay_size" and len(diagnostics.splitlines()) == 1 + 150 // 25
    ref, res = (json.loads((r / "test.json").read_text()) for r in (reference, out))
    assert res["success_rate"] == ref["success_rate"] and res["mean_steps"] == ref["mean_steps"]


def test_corrupt_and_foreign_checkpoints_are_refused(tmp_path):
    run = train(tmp_path, "r", episodes=25)
    ckpt = latest_checkpoint(run / "checkpoints")
    cfg = Trainer.load(run).cfg
    with pytest.raises(CheckpointError, match="belongs to algo='ddqn-her'"):
        load_checkpoint(ckpt, {"algo": "ddqn", "env": cfg.env})
    with pytest.raises(CheckpointError, match="belongs to env="):
        load_checkpoint(ckpt, {"algo": "ddqn-her", "env": "FourRooms-15x15"})
    blob = ckpt / "tensors.safetensors"
    data = bytearray(blob.read_bytes())
    data[len(data) // 2] ^= 0xFF
    blob.write_bytes(bytes(data))
    with pytest.raises(CheckpointError, match="checksum"):
        load_checkpoint(ckpt, {"algo": "ddqn-her"})
    (ckpt / "state.json").write_text("{not json")
    with pytest.raises(CheckpointError, match="corrupt"):
        load_checkpoint(ckpt, {"algo": "ddqn-her"})
    (ckpt / "state.json").write_text(json.dumps({"format": "pickle"}))
    with pytest.raises(CheckpointError, match="not a subgoal checkpoint"):
        load_checkpoint(ckpt, {"algo": "ddqn-her"})


def test_cli_bad_input_is_one_line_and_status_2(tmp_path, capsys):
    cases = [
        (["train", "--algo", "ddqn", "--env", "Nowhere-3x3", "--out", str(tmp_path / "x")], "unknown world"),
        (["train", "--algo", "ddqn", "--set", "agent.q.bogus=1", "--out", str(tmp_path / "x")], "unknown config key"),
        (
            ["train", "--algo", "ddqn", "--set", "agent.epsilon.eps_min=-0.1", "--out", str(tmp_path / "x")],
            "eps_min must lie",
        ),
        (["train", "--algo", "ddqn", "--preset", "fancy", "--out", str(tmp_path / "x")], "unknown preset"),
        (["eval", str(tmp_path)], "not a run directory"),
        (["oracle", "FourRooms-16x16"], "unknown world"),
    ]
    for argv, message in cases:
        assert main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert message in err and "\n" not in err and "Traceback" not in err
    with pytest.raises(SystemExit) as exc:
        main(["train", "--algo", "ppo"])
    assert exc.value.code == 2


def test_existing_run_is_protected(tmp_path, capsys):
    run = train(tmp_path, "r", episodes=25)
    before = (run / "metrics.csv").read_text()
    assert main(["train", "--algo", "ddqn", "--env", "Empty-5x5", "--out", str(run), "--quiet"]) == 2
    assert "already holds a run" in capsys.readouterr().err
    assert (run / "metrics.csv").read_text() == before
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    assert main(["train", "--algo", "ddqn", "--out", str(tmp_path / "other"), "--quiet"]) == 2
    assert (tmp_path / "other" / "notes.txt").read_text() == "mine"
    assert (
        main(
            [
                "train",
                "--algo",
                "ddqn",
                "--env",
                "Empty-5x5",
                "--episodes",
                "25",
                "--out",
                str(run),
                "--overwrite",
                *FAST,
            ]
        )
        == 0
    )
    assert json.loads((run / "test.json").read_text())["algo"] == "ddqn"


def test_cli_eval_plot_render_and_envs(tmp_path, capsys):
    """What each command prints or draws is what the library computes for the same run and seed."""
    from PIL import Image

    run_a = train(tmp_path, "a", episodes=50)
    run_b = train(tmp_path, "b", episodes=50, seed=1)
    capsys.readouterr()
    assert main(["eval", str(run_a), "--episodes", "30", "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    direct = Trainer.load(run_a).final_test(episodes=30, write=False)
    for key in ("test_episodes", "success_rate", "mean_steps", "steps_over_optimal", "optimal_mean_steps"):
        assert json.dumps(printed[key]) == json.dumps(direct[key]), key  # NaN where nothing succeeded
    assert printed["episodes_trained"] == 50 and printed["test_episodes"] == 30

    png = tmp_path / "curves.png"
    assert main(["plot", str(run_a), str(run_b), "--out", str(png)]) == 0
    with Image.open(png) as image:
        assert image.format == "PNG" and image.width > 400 and image.height > 200

    assert main(["render", str(run_a), "--episodes", "2"]) == 0
    trainer = Trainer.load(run_a)
    rng = np.random.default_rng(0)  # render's default --seed
    for k in range(2):
        trace = trainer.algo.trace(*trainer.world.sample_start_goal(rng), rng)
        with Image.open(run_a / "pictures" / f"episode-{k}.gif") as gif:
            assert gif.n_frames == len(trace.poses)  # one frame per pose of the greedy episode

    assert main(["render", "FourRooms-15x15", "--out", str(tmp_path / "world.png")]) == 0
    with Image.open(tmp_path / "world.png") as picture:
        assert picture.size == (17 * 32, 17 * 32)  # 15x15 cells and the outer wall, 32 pixels a cell
    capsys.readouterr()
    assert main(["envs"]) == 0
    listing = capsys.readouterr().out.splitlines()
    rows = {line.split()[0]: line.split() for line in listing[1:] if line.strip()}
    assert rows["FourRooms-15x15"][2] == "Simple-MiniGrid-FourRooms-15x15-v0" and rows["FourRooms-15x15"][3] == "200"
    assert rows["Empty-15x15"][3] == "225"
    continuous = next(line for line in listing if line.startswith("Continuous"))
    assert continuous.endswith("algorithms lrgp, rcvl, sac-her):")  # each that runs there, from its kinds


def test_eval_with_test_time_options_leaves_the_run_alone(tmp_path, capsys):
    run = train(tmp_path, "rcvl", algo="rcvl", episodes=25)
    before = {p.name: p.read_bytes() for p in run.iterdir() if p.is_file()}
    out = tmp_path / "thesis-test.json"
    options = ["agent.shortcut=never", "agent.retry_stuck=false", "agent.step_tiebreak_margin=0.5"]
    argv = ["eval", str(run), "--episodes", "20", *(x for o in options for x in ("--set", o))]
    assert main([*argv, "--out", str(out)]) == 0
    result = json.loads(out.read_text())
    assert result["test_options"] == {"shortcut": "never", "retry_stuck": False, "step_tiebreak_margin": 0.5}
    assert result["test_episodes"] == 20
    assert {p.name: p.read_bytes() for p in run.iterdir() if p.is_file()} == before
    capsys.readouterr()
    for bad in (
        "protocol.test_episodes=5",
        "agent.radius=2",
        "agent.shortcut=sometimes",
        "agent.step_tiebreak_margin=-1",
    ):
        assert main(["eval", str(run), "--set", bad]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("subgoal") and "\n" not in err
    flat = train(tmp_path, "flat", episodes=25)
    assert main(["eval", str(flat), "--set", "agent.shortcut=test"]) == 2  # a flat DDQN has no goal stack
    assert "test-time options of ddqn-her change a trained agent: none" in capsys.readouterr().err


def test_ddqn_her_learns_empty_5x5(tmp_path):
    """A real learning run: fixed seed, 600 episodes, greedy test success >= 0.9."""
    run = train(tmp_path, "learn", episodes=600, extra=["--set", "protocol.test_episodes=200"])
    result = json.loads((run / "test.json").read_text())
    assert result["success_rate"] >= 0.9
    assert result["steps_over_optimal"] <= 1.2


def test_checkpoint_of_another_layout_is_refused(tmp_path, capsys):
    run = train(tmp_path, "r", episodes=25)
    ckpt = latest_checkpoint(run / "checkpoints")
    meta = json.loads((ckpt / "state.json").read_text())
    del meta["state"]["algorithm"]["learners"]["q"]["q_target"]
    (ckpt / "state.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointError, match="does not fit this ddqn-her"):
        Trainer.load(run)
    meta["identity"]["state_version"] = 0
    (ckpt / "state.json").write_text(json.dumps(meta))
    assert main(["eval", str(run)]) == 2
    assert "state_version=0" in capsys.readouterr().err


def test_print_config_shows_every_key_and_writes_nothing(tmp_path, capsys):
    import yaml

    assert (
        main(["train", "--algo", "rcvl", "--set", "agent.radius=3", "--print-config", "--out", str(tmp_path / "x")])
        == 0
    )
    cfg = yaml.safe_load(capsys.readouterr().out)
    assert cfg["agent"]["radius"] == 3 and cfg["agent"]["preliminary"]["repetitions"] == 5
    assert not (tmp_path / "x").exists()


def test_a_run_saved_before_an_option_existed_loads_as_it_ran(tmp_path):
    import yaml

    from subgoal.experiments.config import save_yaml
    from subgoal.experiments.setup import load_run_config, resolve_config

    cfg = resolve_config("rcvl", env="Empty-5x5")
    keys = ("shortcut", "exclude_stack", "retry_stuck", "step_tiebreak")
    assert tuple(getattr(cfg.agent, k) for k in keys) == ("test", True, True, "test")
    save_yaml(cfg, tmp_path / "config.yaml")
    assert load_run_config(tmp_path).agent.shortcut == "test"  # saved with the key: as saved
    data = yaml.safe_load((tmp_path / "config.yaml").read_text())
    for key in keys:
        del data["agent"][key]
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(data))
    old = load_run_config(tmp_path).agent  # saved before the keys: the behaviour it trained with
    assert tuple(getattr(old, k) for k in keys) == ("never", False, False, "never")


def test_an_environment_step_budget_ends_training_at_the_first_evaluation_past_it(tmp_path):
    out = train(tmp_path, "r", episodes=500, extra=["--set", "protocol.max_env_steps=1000"])
    rows = list(csv.DictReader((out / "metrics.csv").open()))
    assert int(rows[-2]["env_steps"]) < 1000 <= int(rows[-1]["env_steps"])
    test = json.loads((out / "test.json").read_text())
    assert test["episodes_trained"] == int(rows[-1]["episode"]) < 500
    assert latest_checkpoint(out / "checkpoints").name == f"ep-{int(rows[-1]['episode']):07d}"
