"""Reading the files a user hands us: regular files only, never more than a bound.

A map or a config that is a link to ``/dev/zero``, a FIFO or a multi-GB file would otherwise be
read until memory runs out, or hang; each is refused with one line naming the file."""

from __future__ import annotations

import os
import stat
from pathlib import Path

from subgoal.errors import UsageError

MAP_BYTES = 64 * 2**20  # a 8,000 x 8,000 map; far beyond what fits in memory to train on
CONFIG_BYTES = 1 * 2**20


def read_bounded(path: str | Path, limit: int, what: str) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes; anything else is a ``UsageError``."""
    try:
        # O_NONBLOCK: opening a FIFO must not wait for a writer; it is refused below
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as exc:
        raise UsageError(f"cannot read {what} {str(path)!r}: {exc.strerror}") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise UsageError(f"{what} {str(path)!r} is not a regular file")
        if info.st_size > limit:
            raise UsageError(f"{what} {str(path)!r} is larger than {limit:,} bytes")
        chunks, total = [], 0
        while chunk := os.read(fd, 1 << 20):  # a file that grows while it is read is still bounded
            total += len(chunk)
            if total > limit:
                raise UsageError(f"{what} {str(path)!r} is larger than {limit:,} bytes")
            chunks.append(chunk)
        return b"".join(chunks)
    except OSError as exc:
        raise UsageError(f"cannot read {what} {str(path)!r}: {exc.strerror}") from None
    finally:
        os.close(fd)


def read_bounded_text(path: str | Path, limit: int, what: str) -> str:
    """A UTF-8 text file (a leading byte-order mark is dropped) of at most ``limit`` bytes."""
    try:
        return read_bounded(path, limit, what).decode("utf-8-sig")
    except UnicodeDecodeError:
        raise UsageError(f"{what} {str(path)!r} is not UTF-8 text") from None
