"""A learner's gradient steps in a child process, on weights shared with the parent.

After a hierarchical episode the low level's DDQN steps and the high level's SAC steps are
independent (other networks, buffers and random streams), but threads of one process do not
overlap them (``benchmarks/hierarchy_speed.py --ops``: 0.97x). In a child process they do, and a
single run then uses both cores of a 2-core machine.

The parent keeps the replay buffer and draws the minibatches, so the random streams are the ones
it would use alone; the child gets the batches through a pipe, steps the shared networks and keeps
the optimiser's state. The parent acts only after the steps are done, so a run is the same with
or without the child (tests/test_update_process.py compares every weight).
"""

from __future__ import annotations

import contextlib
import copy
import signal
from collections.abc import Callable
from typing import TYPE_CHECKING

import torch
import torch.multiprocessing as mp

from subgoal.errors import UpdateProcessError

if TYPE_CHECKING:
    from subgoal.learners.ddqn import DDQNSteps, UpdateStats


class UpdateProcess:
    """Runs ``steps.run(batches)`` in a child process; the same runner interface as ``DDQNSteps``.

    Args:
        steps: The steps to move; their networks are moved to shared memory (in place) and their
            optimiser's state is handed to the child, which owns it from now on.
        threads: Torch threads of the child.
    """

    def __init__(self, steps: DDQNSteps, threads: int):
        steps.q.share_memory()  # the parent acts with what the child writes: no copies either way
        steps.q_target.share_memory()
        context = mp.get_context("spawn")  # a clean interpreter: no forked torch or OpenMP state
        self._conn, child_end = context.Pipe()
        self._process = context.Process(
            target=_serve,
            # The encoder goes as a copy: sharing moves a tensor's storage, and numpy views of the
            # old storage (the learners' acting tables) would be left pointing at freed memory.
            args=(child_end, steps.q, steps.q_target, copy.deepcopy(steps.encoder), steps.cfg, threads),
            daemon=True,  # never outlives the run
            name="subgoal-update-process",
        )
        self._process.start()
        child_end.close()
        self.load_optimizer_state(steps.optimizer.state_dict())

    def _call(self, *message):
        self._send(message)
        return self._receive()

    def _send(self, message) -> None:
        try:
            self._conn.send(message)
        except (BrokenPipeError, EOFError, OSError):
            raise UpdateProcessError(self._gone()) from None

    def _receive(self):
        try:
            status, value = self._conn.recv()
        except (EOFError, OSError):
            raise UpdateProcessError(self._gone()) from None
        if status == "error":
            raise UpdateProcessError(f"the update process failed: {value}")
        return value

    def _gone(self) -> str:
        self._process.join(timeout=1)
        return f"the update process stopped (exit code {self._process.exitcode})"

    def submit(self, batches) -> Callable[[], UpdateStats]:
        self._send(("run", batches))
        return self._receive

    def optimizer_state(self) -> dict:
        return self._call("get_optimizer")

    def load_optimizer_state(self, state: dict) -> None:
        self._call("set_optimizer", state)

    def close(self) -> None:
        if self._process.is_alive():
            with contextlib.suppress(OSError):  # it may die between the check and the send
                self._conn.send(("stop",))
            self._process.join(timeout=5)
        if self._process.is_alive():
            self._process.kill()
        self._conn.close()


def _serve(conn, q, q_target, encoder, cfg, threads: int) -> None:
    """The child: answer the parent's requests until it says stop or goes away."""
    from subgoal.learners.ddqn import DDQNSteps

    # Ctrl-C is for the parent to handle; the child ends when the parent stops it or goes away
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    torch.set_num_threads(threads)
    steps = DDQNSteps(q, q_target, encoder, cfg)
    handlers = {
        "run": steps.run,
        "get_optimizer": steps.optimizer_state,
        "set_optimizer": steps.load_optimizer_state,
    }
    while True:
        try:
            command, *args = conn.recv()
        except (EOFError, OSError):  # the parent is gone
            return
        if command == "stop":
            return
        try:
            reply = ("ok", handlers[command](*args))
        except Exception as exc:  # reported to the parent, which stops the run with one line
            reply = ("error", f"{type(exc).__name__}: {exc}")
        conn.send(reply)
