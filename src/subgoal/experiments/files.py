"""The run's files: atomic writes (a temporary file in the same folder, flushed, then renamed)
and reads that name the file in one line when it is unreadable or not what it should be."""

from __future__ import annotations

import csv
import errno
import io
import json
import os
import tempfile
from pathlib import Path

from subgoal.errors import UsageError
from subgoal.inputs import read_bounded_text

RESULT_BYTES = 256 * 2**20  # a run's own files: metrics of millions of evaluations still fit

_UMASK = os.umask(0)
os.umask(_UMASK)


_TEMPORARY = ".tmp"


def atomic_write_bytes(path: Path, data: bytes) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=_TEMPORARY, dir=path.parent)
    try:
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp creates 0600; give the file ordinary permissions
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def temporary_target(name: str) -> str | None:
    """The file an ``atomic_write_bytes`` temporary called ``name`` was to become, or None when
    ``name`` is no such temporary; a process killed (SIGKILL) mid-write leaves one behind."""
    if not (name.startswith(".") and name.endswith(_TEMPORARY)):
        return None
    target, dot, _random = name[1 : -len(_TEMPORARY)].rpartition(".")
    return target if dot and target else None


def read_text(path: Path, what: str = "file", limit: int = RESULT_BYTES) -> str:
    """A text file's content; an unreadable, oversized, non-regular or non-UTF-8 file is one line naming it."""
    return read_bounded_text(path, limit, what)


def open_own(path: Path, flags: int, mode: int = 0o644) -> int:
    """``os.open`` of a file of the run; a symbolic link planted in its place is refused, never followed."""
    try:
        return os.open(path, flags | os.O_NOFOLLOW, mode)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise UsageError(f"{str(path)!r} is a symbolic link; a run writes only its own files") from None
        raise


def append_text(path: Path, text: str) -> None:
    """Append to a file of the run (never through a planted link)."""
    fd = open_own(path, os.O_WRONLY | os.O_APPEND)
    with os.fdopen(fd, "a", newline="") as fh:
        fh.write(text)


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def atomic_write_json(path: Path, obj) -> None:
    atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=False) + "\n")


def read_metric_rows(path: Path, numeric: tuple[str, ...] = ("episode", "success_rate")) -> list[dict]:
    """The rows of a metrics.csv (or a diagnostics.csv: ``numeric=("episode",)``); a file that is not
    one is one line naming it."""
    try:
        rows = list(csv.DictReader(io.StringIO(read_text(path, "metrics file"))))
        for row in rows:
            int(row["episode"]), [float(row[k]) for k in numeric]
    except (KeyError, TypeError, ValueError, csv.Error):
        raise UsageError(f"{str(path)!r} is not a metrics file of a subgoal run (unreadable rows)") from None
    return rows


def read_json(path: Path) -> dict:
    """A test result; a file that is not one is one line naming it."""
    try:
        data = json.loads(read_text(path, "result file"))
    except (ValueError, RecursionError):
        raise UsageError(f"{str(path)!r} is not valid JSON") from None
    if not isinstance(data, dict):
        raise UsageError(f"{str(path)!r} does not hold a test result")
    return data


def archive_name(path: str) -> str:
    """A recorded run path from its ``results/runs/`` (or ``runs/``) folder on: the part every
    checkout shares, without the recording machine's own prefix."""
    parts = Path(path).parts
    if "runs" not in parts:
        return path
    start = parts.index("runs")
    if start and parts[start - 1] == "results":
        start -= 1
    return str(Path(*parts[start:]))
