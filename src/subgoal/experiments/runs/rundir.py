"""A run directory: what marks it as a subgoal run, what the run writes there, and the lock
that keeps a second writer out while one process holds it.

The lock is an ``flock`` on ``.lock``: the kernel drops it when its process ends, however it
ends, so a killed run never leaves a lock behind that blocks its resume.
"""

from __future__ import annotations

import fcntl
import fnmatch
import json
import os
import shutil
from pathlib import Path

from subgoal.errors import UsageError
from subgoal.experiments.files import atomic_write_json, open_own, temporary_target

MARKER = "subgoal-run.json"
LOCK = ".lock"
MARKER_FORMAT = "subgoal-run/1"
# Everything a run (and the commands on it) writes into its directory; nothing else is ever deleted.
RUN_FILES = (
    MARKER,
    LOCK,
    "config.yaml",
    "metrics.csv",
    "diagnostics.csv",
    "map.txt",
    "test.json",
    "test-*.json",  # interim tests (test-ep10000.json) and tests with other options (test-edges=oracle.json)
    "options.json",  # a study's options sweep
    "events.out.tfevents.*",
    "error.txt",
    "adopted.json",
    "checkpoints",
    "pictures",
)


class RunBusyError(UsageError):
    """Another live process holds the run directory."""


def is_run_dir(path: Path) -> bool:
    """A run directory, marked or from before the marker existed (it has a config.yaml)."""
    return (Path(path) / "config.yaml").is_file()


def is_marked_run(path: Path) -> bool:
    try:
        return json.loads((Path(path) / MARKER).read_text()).get("format") == MARKER_FORMAT
    except (OSError, ValueError, AttributeError):
        return False


def check_out_path(out: Path) -> None:
    """Refuse an output path that cannot be a run directory, before anything is written."""
    try:
        str(out).encode("utf-8")
    except UnicodeEncodeError:
        raise UsageError(f"the run directory {str(out)!r} is not a UTF-8 path; choose another --out") from None
    if out.exists() and not out.is_dir():
        raise UsageError(f"{str(out)!r} is a file, not a directory; choose another --out")


def _is_run_file(name: str) -> bool:
    return any(fnmatch.fnmatchcase(name, pattern) for pattern in RUN_FILES)


def is_half_written(name: str) -> bool:
    """A temporary of a run file that a process killed mid-write left behind."""
    target = temporary_target(name)
    return target is not None and _is_run_file(target)


def is_empty(out: Path) -> bool:
    """Nothing in ``out`` but (perhaps) the lock and half-written run files: a run killed while it
    wrote its marker holds no more than that, and it never began."""
    return all(p.name == LOCK or is_half_written(p.name) for p in out.iterdir())


def clear_run(out: Path) -> None:
    """Delete what a run wrote into ``out`` (the lock stays: its holder is replacing the run)."""
    for path in out.iterdir():
        if path.name == LOCK or not (_is_run_file(path.name) or is_half_written(path.name)):
            continue
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        else:
            path.unlink()


def write_marker(out: Path) -> None:
    atomic_write_json(out / MARKER, {"format": MARKER_FORMAT})


def is_held(out: Path) -> bool:
    """Whether a live process holds ``out``'s lock; a probe that never creates the lock or keeps it."""
    try:
        fd = os.open(Path(out) / LOCK, os.O_RDONLY)
    except FileNotFoundError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(fd)  # drops the probe's own shared hold at once
    return False


class RunLock:
    """An exclusive hold on a run directory for the life of this process (or until ``release``)."""

    def __init__(self, out: Path):
        self._fd: int | None = None
        self.path = Path(out) / LOCK
        fd = open_own(self.path, os.O_RDWR | os.O_CREAT)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
            os.close(fd)
            raise RunBusyError(
                f"{str(out)!r} is in use by another process (pid {holder}); wait for it to finish or stop it"
            ) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self._fd = fd

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)  # closing the descriptor drops the flock
            self._fd = None

    def __del__(self) -> None:
        self.release()
