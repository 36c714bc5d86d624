"""Child processes that never outlive the process that started them."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import threading
import time


def die_with_parent(parent_pid: int, every: float = 0.5) -> None:
    """Leave (at once, as SIGKILL would) when the parent is gone, however it went.

    A watcher thread compares the parent's pid with ``os.getppid()``, which changes when the parent
    dies and the child is handed to another. (The kernel's PR_SET_PDEATHSIG would fire when the
    *thread* that started the child ends, and a process pool starts its replacement workers from a
    thread of its own: idle workers were killed holding the pool's queue lock.)"""

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(every)
        os._exit(1)

    threading.Thread(target=watch, name="die-with-parent", daemon=True).start()


def _proc_stat(pid: int) -> tuple[int, int] | None:
    """(parent pid, start time in clock ticks) of a live process, from /proc; None if it is gone."""
    try:
        text = open(f"/proc/{pid}/stat").read()  # noqa: SIM115 (read at once)
    except OSError:
        return None
    fields = text[text.rindex(")") + 2 :].split()  # the name may hold spaces and parentheses
    return int(fields[1]), int(fields[19])


def descendants(pid: int) -> dict[int, int]:
    """Every live process below ``pid`` (children, theirs, ...), each with its start time."""
    children: dict[int, list[int]] = {}
    starts: dict[int, int] = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit() and (stat := _proc_stat(int(entry))) is not None:
            children.setdefault(stat[0], []).append(int(entry))
            starts[int(entry)] = stat[1]
    found: dict[int, int] = {}
    todo = list(children.get(pid, []))
    while todo:
        child = todo.pop()
        if child not in found:
            found[child] = starts[child]
            todo.extend(children.get(child, []))
    return found


def reap_when_gone(parent_pid: int, processes: dict[int, int]) -> subprocess.Popen:
    """A watchdog process that SIGKILLs ``processes`` (pid: start time) once ``parent_pid`` is gone,
    however it went: services a process started (a local Ray's) do not outlive it. Stop the
    watchdog with ``terminate()`` when the services were shut down in order."""
    listing = ",".join(f"{pid}:{start}" for pid, start in processes.items())
    code = f"from subgoal.processes import _reap; _reap({parent_pid}, {listing!r})"
    return subprocess.Popen([sys.executable, "-c", code], start_new_session=True, stdin=subprocess.DEVNULL)


def _reap(parent_pid: int, listing: str, every: float = 0.5) -> None:
    while _proc_stat(parent_pid) is not None:
        time.sleep(every)
    for item in listing.split(","):
        pid, start = map(int, item.split(":"))
        stat = _proc_stat(pid)
        if stat is not None and stat[1] == start:  # the same process, not a later one of its pid
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)
