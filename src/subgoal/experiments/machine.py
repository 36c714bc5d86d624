"""The machine a run trained and tested on, in one line (every test.json names it)."""

from __future__ import annotations

import platform
from pathlib import Path


def machine() -> str:
    """One line naming the machine: CPU and the vector instructions torch's kernels use on it (one
    model name covers CPUs whose kernels, and so whose rounding and speed, differ), cores, memory,
    Python and torch."""
    import os

    import torch

    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        memory = f"{os.sysconf('SC_PAGE_SIZE') * os.sysconf('SC_PHYS_PAGES') / 2**30:.0f} GiB"
    except (ValueError, OSError, AttributeError):
        memory = "memory unknown"
    cpu = f"{cpu} ({torch.backends.cpu.get_cpu_capability()})"
    return f"{cpu}, {os.cpu_count()} cores, {memory}, Python {platform.python_version()}, torch {torch.__version__}"
