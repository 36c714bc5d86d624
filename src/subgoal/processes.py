"""Child processes that never outlive the process that started them."""

from __future__ import annotations

import os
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
