"""The low level's gradient steps in a second process (protocol.update_process)."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest
import torch
from helpers import metrics_without_wall, outcome, train

from subgoal.algorithms import build_algorithm
from subgoal.cli import main
from subgoal.errors import UpdateProcessError
from subgoal.experiments.runs.checkpoint import latest_checkpoint, load_checkpoint
from subgoal.experiments.runs.trainer import identity, make_world
from subgoal.experiments.setup import resolve_config


def _leaves(tree, prefix=""):
    if isinstance(tree, dict):
        for key, value in tree.items():
            yield from _leaves(value, f"{prefix}/{key}")
    else:
        yield prefix, tree


def _same(a, b) -> bool:
    if isinstance(a, torch.Tensor):
        return torch.equal(a, b)
    if isinstance(a, np.ndarray):
        return np.array_equal(a, b)
    return a == b


def test_a_run_with_the_update_process_is_the_same_run(tmp_path):
    """Every metric, the test and every weight, optimiser moment and random state of the
    checkpoint agree with the run in one process."""
    sets = ("--set", "protocol.update_process=true")
    alone = train(tmp_path, "alone", algo="rcvl", env="FourRooms-5x5", episodes=75)
    beside = train(tmp_path, "beside", algo="rcvl", env="FourRooms-5x5", episodes=75, extra=sets)
    assert metrics_without_wall(alone) == metrics_without_wall(beside)
    ta, tb = (json.loads((r / "test.json").read_text()) for r in (alone, beside))
    assert outcome(ta) == outcome(tb)
    cfg = resolve_config("rcvl", env="FourRooms-5x5")
    expected = identity(cfg, make_world(cfg)[0])
    (_, sa), (_, sb) = (load_checkpoint(latest_checkpoint(r / "checkpoints"), expected) for r in (alone, beside))
    la, lb = dict(_leaves(sa["algorithm"])), dict(_leaves(sb["algorithm"]))
    assert la.keys() == lb.keys() and any("low/optimizer/state" in k for k in la)
    assert [k for k in la if not _same(la[k], lb[k])] == []


def _trained_rcvl(episodes: int):
    cfg = resolve_config("rcvl", env="FourRooms-5x5")
    algo = build_algorithm("rcvl", make_world(cfg)[0], cfg.agent, 0)
    for e in range(episodes):
        algo.train_episode(e)
    return algo


def test_state_goes_in_and_out_of_the_update_process():
    """A checkpoint taken while the child owns the optimiser carries its moments; one loaded
    while it runs reaches it; after close the learner updates in its own process again."""
    algo = _trained_rcvl(5)
    algo.start_update_process(1)
    try:
        for e in range(5, 10):
            algo.train_episode(e)
        state = copy.deepcopy(algo.state_dict())  # a state dict holds the live tensors
        steps = state["learners"]["low"]["optimizer"]["state"][0]["step"]
        assert float(steps) == algo.learners.low.gradient_steps > 0
        twin = _trained_rcvl(0)
        twin.start_update_process(1)
        twin.load_state_dict(state)
        # torch's generator is one per process: each agent's episode starts from the saved one
        for agent in (algo, twin):
            torch.set_rng_state(state["torch_rng"])
            agent.train_episode(10)
        assert torch.equal(algo.learners.low.q[0].weight, twin.learners.low.q[0].weight)
        twin.close()
        twin.load_state_dict(state)
        twin.train_episode(10)  # in this process now, from the same state: the same step
        assert torch.equal(algo.learners.low.q[0].weight, twin.learners.low.q[0].weight)
    finally:
        algo.close()


def test_a_dead_update_process_is_reported_not_hidden():
    algo = _trained_rcvl(3)
    algo.start_update_process(1)
    algo.learners.low._runner._process.kill()
    algo.learners.low._runner._process.join()
    with pytest.raises(UpdateProcessError, match="update process stopped"):
        algo.train_episode(3)
    algo.close()  # does not raise a second time ...
    with pytest.raises(UpdateProcessError):  # ... and never falls back to stale optimiser state
        algo.learners.low.update()


def test_update_process_needs_a_hierarchy(tmp_path, capsys):
    args = ["train", "--algo", "ddqn", "--env", "Empty-5x5", "--out", str(tmp_path / "r"), "--quiet"]
    assert main([*args, "--set", "protocol.update_process=true"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "single learner" in err


def test_a_failed_update_process_ends_the_command_with_one_line(tmp_path, capsys, monkeypatch):
    def fail(self, n_steps=None):
        raise UpdateProcessError("the update process stopped (exit code -9)")

    monkeypatch.setattr("subgoal.learners.ddqn.GoalDDQN.update_async", fail)
    args = ["train", "--algo", "rcvl", "--env", "FourRooms-5x5", "--episodes", "50", "--out", str(tmp_path / "r")]
    assert main([*args, "--quiet", "--set", "protocol.update_process=true"]) == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "update process stopped" in err and "resume" in err


@pytest.mark.parametrize("cores", [1, 2])
def test_a_run_alone_on_a_machine_with_two_cores_gets_the_update_process(monkeypatch, cores):
    from subgoal.experiments import setup

    monkeypatch.setattr(setup, "usable_cores", lambda: cores)
    alone = resolve_config("rcvl", env="FourRooms-5x5", alone=True)
    assert alone.protocol.update_process is (cores >= 2)
    assert not resolve_config("rcvl", env="FourRooms-5x5").protocol.update_process  # a study's trial
    assert not resolve_config("ddqn-her", env="Empty-5x5", alone=True).protocol.update_process  # one learner
    told = resolve_config("rcvl", alone=True, overrides={"protocol": {"update_process": False}})
    assert not told.protocol.update_process  # the user's word stands


def _steps_that_fail_to_build():
    raise RuntimeError("no steps here")


def test_a_child_that_cannot_build_its_steps_reports_its_own_error():
    from subgoal.learners.update_process import UpdateProcess

    with pytest.raises(UpdateProcessError, match="RuntimeError: no steps here"):
        UpdateProcess(_steps_that_fail_to_build, {}, threads=1)


def test_a_reply_still_owed_is_taken_before_the_next_request():
    """Ctrl-C while steps were running leaves their reply in the pipe; closing the learner then asks
    for the optimiser state, and must get that, not the steps' statistics."""
    algo = _trained_rcvl(3)
    algo.start_update_process(1)
    low = algo.learners.low
    low.update_async()  # submitted, its result never taken
    state = low._runner.optimizer_state()
    assert isinstance(state, dict) and "state" in state
    algo.close()


class _InterruptedPipe:
    """The parent's end of the pipe, with Ctrl-C landing once in ``where``: before a request is
    written (``send``) or just after a reply is read (``recv``)."""

    def __init__(self, conn, where: str):
        self._conn, self._where = conn, where

    def send(self, message):
        if self._where == "send":
            self._where = ""
            raise KeyboardInterrupt
        self._conn.send(message)

    def recv(self):
        reply = self._conn.recv()
        if self._where == "recv":
            self._where = ""
            raise KeyboardInterrupt
        return reply

    def close(self):
        self._conn.close()


@pytest.mark.parametrize("where", ["send", "recv"])
def test_closing_after_an_interrupted_message_never_waits_for_a_reply(where):
    """A request counted but never sent (or a reply read but not taken) is no reply to wait for:
    closing the learner afterwards kills the child at once instead of blocking on the pipe."""
    import threading

    algo = _trained_rcvl(3)
    algo.start_update_process(1)
    runner = algo.learners.low._runner
    runner._conn = _InterruptedPipe(runner._conn, where)
    with pytest.raises(KeyboardInterrupt):
        runner.optimizer_state()
    said = []

    def ask_again_then_close():  # in a thread: a receive that waits for ever must not hang the suite
        try:
            runner.optimizer_state()
        except UpdateProcessError as error:
            said.append(str(error))
        algo.close()
        said.append("closed")

    after = threading.Thread(target=ask_again_then_close, daemon=True)
    after.start()
    after.join(timeout=30)
    assert said == ["the update process was interrupted", "closed"]
    assert not runner._process.is_alive()
    with pytest.raises(UpdateProcessError):  # its optimiser state is lost, never silently reset
        algo.learners.low.update()


UNGUARDED_SCRIPT = """
import subgoal
protocol = {{"update_process": {update}, "eval_every": 25, "eval_episodes": 5, "test_episodes": 10}}
run = subgoal.train("rcvl", "FourRooms-5x5", episodes=50, out="run", protocol={{**protocol, "checkpoint_every": 25}})
print("success", run.test["success_rate"], run.config.protocol.update_process)
"""


def test_an_unguarded_script_trains_with_the_update_process(tmp_path):
    """A spawned child re-imports ``__main__`` by its file; a top-level train call must not run twice."""
    import subprocess
    import sys

    script = tmp_path / "train.py"
    script.write_text(UNGUARDED_SCRIPT.format(update="True"))
    done = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip().endswith("True")


def test_ctrl_c_ends_a_run_with_its_update_process_in_one_line(tmp_path):
    import signal
    import subprocess
    import time

    from helpers import cli_process

    out = tmp_path / "r"
    argv = ["train", "--algo", "rcvl", "--env", "FourRooms-15x15", "--episodes", "5000", "--out", str(out), "--quiet"]
    argv += ["--set", "protocol.update_process=true"]
    process = subprocess.Popen(
        cli_process(argv),
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 120

    def evaluated() -> bool:  # the first evaluation's row: training (and the update process) under way
        metrics = out / "metrics.csv"
        return metrics.is_file() and len(metrics.read_text().splitlines()) >= 2

    while not evaluated() and time.monotonic() < deadline:
        time.sleep(0.2)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130, err[-3000:]
    assert err.strip().count("\n") == 0 and "interrupted" in err, err[-2000:]


INTERRUPTED_RECEIVE_SCRIPT = """
import signal, sys, time
from subgoal.algorithms import build_algorithm
from subgoal.experiments.runs.trainer import make_world
from subgoal.experiments.setup import resolve_config

def interrupt(*_):
    raise KeyboardInterrupt

if __name__ == "__main__":
    cfg = resolve_config("rcvl", env="FourRooms-5x5")
    algo = build_algorithm("rcvl", make_world(cfg)[0], cfg.agent, 0)
    algo.train_episode(0)
    algo.start_update_process(1)
    runner = algo.learners.low._runner
    start = time.perf_counter()
    runner.optimizer_state()
    signal.signal(signal.SIGALRM, interrupt)
    signal.setitimer(signal.ITIMER_REAL, float(sys.argv[1]) * (time.perf_counter() - start))
    try:
        while True:
            runner.optimizer_state()
    except KeyboardInterrupt:
        pass
    start = time.perf_counter()
    algo.close()
    print(time.perf_counter() - start)
"""


@pytest.mark.parametrize("at", [0.3, 0.6, 0.9])
def test_ctrl_c_while_the_optimiser_state_comes_back_is_silent_and_quick(tmp_path, at):
    """The state crosses the pipe as bytes, so no half-done handle fetch is left for either process
    to complain about, and a child blocked sending its reply is not waited for."""
    import subprocess
    import sys

    script = tmp_path / "interrupt.py"
    script.write_text(INTERRUPTED_RECEIVE_SCRIPT)
    done = subprocess.run([sys.executable, str(script), str(at)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and done.stderr == "", done.stderr[-2000:]
    assert float(done.stdout) < 3.0  # not the 5 s a blocked child would be given
