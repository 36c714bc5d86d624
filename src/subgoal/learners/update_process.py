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
import dataclasses
import os
import signal
import sys
from collections.abc import Callable, Iterator
from typing import Any, Protocol

import numpy as np
import torch
import torch.multiprocessing as mp

from subgoal.errors import UpdateProcessError


class Steps(Protocol):
    """What a learner's gradient steps offer, in this process or in the child."""

    def run(self, batches: list) -> Any: ...

    def optimizer_state(self) -> dict: ...

    def load_optimizer_state(self, state: dict) -> None: ...


class UpdateProcess:
    """Runs a learner's ``Steps`` in a child process: ``submit(batches)`` there, the result when asked.

    Args:
        make_steps: A picklable call that builds the steps in the child, on networks the caller has
            put in shared memory (the parent acts with what the child writes).
        optimizer_state: The optimiser's state so far; the child owns it from now on.
        threads: Torch threads of the child.
    """

    def __init__(self, make_steps: Callable[[], Steps], optimizer_state: dict, threads: int):
        context = mp.get_context("spawn")  # a clean interpreter: no forked torch or OpenMP state
        self._conn, child_end = context.Pipe()
        self._process = context.Process(
            target=_serve,
            args=(child_end, threads),
            daemon=True,  # never outlives the run
            name="subgoal-update-process",
        )
        with _main_module_hidden():
            self._process.start()
        child_end.close()
        self._owed = 0  # replies the child sends or will send that were not yet read
        # An interruption (Ctrl-C) while a message is in flight leaves the pipe in doubt: a request
        # counted but never sent, half a reply, a reply read but not counted. Any of them would
        # make the next receive wait for ever, so from then on every call fails at once instead.
        self._torn = False
        # Sent after the start, not as the target's arguments: a failure to rebuild the steps in the
        # child is then the child's own error message, not a dead process.
        self._call("init", make_steps)
        self.load_optimizer_state(optimizer_state)

    def _call(self, *message):
        while self._owed:  # a request's reply comes after the replies still owed
            self._receive()
        self._request(message)
        return self._receive()

    def _request(self, message) -> None:
        self._check_whole()
        # owed from before the send, so ``close`` never waits for a child that may be blocked
        # sending the reply; in doubt until sent, and cleared only when nothing was cut short
        self._torn = True
        self._owed += 1
        try:
            self._conn.send(message)
        except (BrokenPipeError, EOFError, OSError):
            self._torn = False  # nothing in doubt: the child is gone, and every call says so
            raise UpdateProcessError(self._gone()) from None
        self._torn = False

    def _receive(self):
        self._check_whole()
        self._torn = True
        try:
            status, value = self._conn.recv()
        except (EOFError, OSError):
            self._torn = False
            raise UpdateProcessError(self._gone()) from None
        self._owed -= 1
        self._torn = False
        if status == "error":
            raise UpdateProcessError(f"the update process failed: {value}")
        return value

    def _check_whole(self) -> None:
        if self._torn:
            raise UpdateProcessError("the update process was interrupted")

    def _gone(self) -> str:
        self._process.join(timeout=1)
        return f"the update process stopped (exit code {self._process.exitcode})"

    def submit(self, batches) -> Callable[[], Any]:
        self._request(("run", batches))
        return self._receive

    def optimizer_state(self) -> dict:
        return _tensors(self._call("get_optimizer"))

    def load_optimizer_state(self, state: dict) -> None:
        self._call("set_optimizer", _tensor_bytes(state))

    def close(self) -> None:
        if self._owed:  # it may be blocked sending a reply nobody reads; its state is lost anyway
            self._process.kill()
        if self._process.is_alive():
            with contextlib.suppress(OSError):  # it may die between the check and the send
                self._conn.send(("stop",))
            self._process.join(timeout=5)
        if self._process.is_alive():
            self._process.kill()
        self._conn.close()


@dataclasses.dataclass
class _TensorBytes:
    """A tensor that crosses the pipe as its bytes.

    A tensor pickled by torch.multiprocessing crosses as a shared-memory handle that the receiver
    fetches afterwards over a socket from the sender's resource-sharing thread; a receive cut short
    by Ctrl-C leaves that fetch half done and the sender's thread prints a traceback. The
    optimiser's state moves only at start, checkpoint and end, so copying it costs nothing that
    matters."""

    array: np.ndarray


def _tensor_bytes(value):
    if isinstance(value, torch.Tensor):
        return _TensorBytes(value.detach().cpu().numpy().copy())
    if isinstance(value, dict):
        return {key: _tensor_bytes(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return type(value)(_tensor_bytes(item) for item in value)
    return value


def _tensors(value):
    if isinstance(value, _TensorBytes):
        return torch.from_numpy(value.array)
    if isinstance(value, dict):
        return {key: _tensors(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return type(value)(_tensors(item) for item in value)
    return value


@contextlib.contextmanager
def _main_module_hidden() -> Iterator[None]:
    """Start a spawned child without re-running the parent's script.

    A spawned child imports the parent's ``__main__`` by its file, so an unguarded script that
    trains would train again in the child. The child needs nothing from ``__main__`` (its steps
    are built from subgoal's own classes), so it is started as from an interactive interpreter,
    which has no main file to import."""
    main = sys.modules["__main__"]
    spec, file = getattr(main, "__spec__", None), getattr(main, "__file__", None)
    main.__spec__ = None
    if file is not None:
        del main.__file__
    try:
        yield
    finally:
        main.__spec__ = spec
        if file is not None:
            main.__file__ = file


def _serve(conn, threads: int) -> None:
    """The child: answer the parent's requests until it says stop or goes away."""
    # Ctrl-C is for the parent to handle; the child ends when the parent stops it or goes away
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    torch.set_num_threads(threads)
    handlers: dict[str, Callable] = {}

    def init(make_steps: Callable[[], Steps]) -> None:
        steps = make_steps()
        handlers.update(
            run=steps.run,
            get_optimizer=lambda: _tensor_bytes(steps.optimizer_state()),
            set_optimizer=lambda state: steps.load_optimizer_state(_tensors(state)),
        )

    handlers["init"] = init
    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):  # the parent is gone
            return
        except Exception as exc:  # a message that does not unpickle here
            conn.send(("error", f"{type(exc).__name__}: {exc}"))
            continue
        command, *args = message
        if command == "stop":
            # nothing of the child outlives it (the weights it wrote are the parent's shared memory):
            # skip the interpreter's teardown, which takes seconds on a loaded machine
            os._exit(0)
        try:
            reply = ("ok", handlers[command](*args))
        except Exception as exc:  # reported to the parent, which stops the run with one line
            reply = ("error", f"{type(exc).__name__}: {exc}")
        conn.send(reply)
