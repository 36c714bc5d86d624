"""How much memory a world needs, estimated from its map before anything large is allocated.

The tables that grow with the world: the hierarchies' reachability bits (poses x goals / 8 bytes)
and vicinity memory (cells x poses / 8 bytes), a network pass over every pose (about 4 KB a pose of
activations), the oracle's distance rows (4 bytes a pose each, in a bounded cache), and pictures
(tile^2 x 3 bytes a cell, a frame per step). A world whose estimate
exceeds the limit (``SUBGOAL_MEMORY_LIMIT`` bytes, else 80% of this machine's memory) is refused
with one line that names its size and the memory it would need.
"""

from __future__ import annotations

import math
import os

from subgoal.worlds.layout import Layout

N_DIRS = 4
ORACLE_CACHE_BYTES = 256 * 2**20  # the oracle's cache of distance rows, and its working set
HIERARCHIES = ("lrgp", "rcrl", "rcvl")


class WorldTooLarge(ValueError):
    """A world whose tables would not fit in memory."""


def memory_limit() -> int:
    """``SUBGOAL_MEMORY_LIMIT`` (bytes: ``2e9``, ``2000000000``), else 80% of this machine's memory."""
    text = os.environ.get("SUBGOAL_MEMORY_LIMIT")
    if text:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and value >= 1):
            raise ValueError(f"SUBGOAL_MEMORY_LIMIT must be a positive number of bytes (say 8e9), got {text!r}")
        return int(value)
    return int(0.8 * os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))


def _gb(n: float) -> str:
    return f"{n / 2**30:,.1f} GB" if n >= 2**30 else f"{n / 2**20:,.0f} MB"


def check_bytes_fit(name: str, need: float, what: str) -> None:
    """Refuse ``need`` bytes over the limit, naming what needs them."""
    limit = memory_limit()
    if need > limit:
        raise WorldTooLarge(
            f"{name} is too large: {what} would need about {_gb(need)}, more than the limit of {_gb(limit)}"
        )


def _check(layout: Layout, need: float, what: str) -> None:
    cells = int((~layout.walls).sum())
    name = f"world {layout.name!r} ({layout.width}x{layout.height}, {cells:,} free cells, {cells * N_DIRS:,} poses)"
    check_bytes_fit(name, need, what)


def world_bytes(cells: int) -> int:
    """The tables every use of a world builds: the transition table and the oracle's sparse graph."""
    return cells * N_DIRS * 3 * 8 * 2


def run_bytes(layout: Layout, algo: str) -> int:
    """Memory of the world-sized tables of a training run (replay buffers excluded: the config sizes them)."""
    cells = int((~layout.walls).sum())
    poses = cells * N_DIRS
    tables = world_bytes(cells)
    tables += poses * 4 * 1024  # a network pass over every pose (greedy tables): activations, input features
    if algo in HIERARCHIES:
        tables += (poses + cells) * ((poses + 7) // 8)  # reachability bits, vicinity bits
    return tables + ORACLE_CACHE_BYTES


def check_run_fits(layout: Layout, algo: str) -> None:
    _check(layout, run_bytes(layout, algo), f"a {algo} run's tables")


def check_oracle_fits(layout: Layout) -> None:
    """The oracle's summary visits every pair of poses: bounded by its time as much as its memory."""
    poses = int((~layout.walls).sum()) * N_DIRS
    _check(layout, poses * 3 * 8 * 2 + ORACLE_CACHE_BYTES, "the oracle's summary")
    if poses > 200_000:
        raise WorldTooLarge(
            f"world {layout.name!r} has {poses:,} poses: the oracle's summary would compute "
            f"{poses**2:.1e} pose-to-pose distances; the limit is 200,000 poses"
        )


def check_render_fits(layout: Layout, frames: int, tile: int) -> None:
    per_frame = layout.height * layout.width * tile * tile * 3
    _check(layout, per_frame * frames, f"a picture of {frames} frames")
