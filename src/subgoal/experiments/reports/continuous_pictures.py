"""A continuous episode drawn over its maze: the walls, the path the ball took, start and goal
with the success radius, and (hierarchies) the cells it was sent to."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def draw_continuous_trace(world, trace, path: Path, subgoal_cells: list[int] | None = None) -> Path:
    """Write one episode's picture to ``path`` (PNG)."""
    cells = world.cells
    left, top = cells.centre_xy[0] - cells.half_extent[0], cells.centre_xy[1] + cells.half_extent[1]
    extent = (left, left + 2 * cells.half_extent[0], top - 2 * cells.half_extent[1], top)
    fig, ax = plt.subplots(figsize=(0.5 * cells.cols + 1, 0.5 * cells.rows + 1))
    ax.imshow(cells.walls, cmap="Greys", vmin=0, vmax=1.4, extent=extent, interpolation="nearest")
    for cell in subgoal_cells or []:
        x, y = cells.centre(np.array(cell))
        half = cells.cell_size / 2
        ax.add_patch(plt.Rectangle((x - half, y - half), 2 * half, 2 * half, color="tab:orange", alpha=0.3))
    xy = np.asarray(trace.positions)
    ax.plot(xy[:, 0], xy[:, 1], color="tab:blue", lw=1.5)
    ax.plot(*xy[0], "o", color="tab:green", label="start")
    goal = np.asarray(trace.goal_position)
    ax.add_patch(plt.Circle(tuple(goal), world.threshold, color="tab:red", alpha=0.3))
    ax.plot(*goal, "*", color="tab:red", ms=12, label="goal")
    outcome = "reached" if trace.success else "not reached"
    ax.set_title(f"{world.name}: {len(xy) - 1} steps, goal {outcome}", fontsize=9)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
