"""The path drawn by the high level (thesis Figs 5.16-5.19): the start, the subgoals
numbered and coloured by order, the goal, the walked trajectory and (RCRL) the moves by hand."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from subgoal.algorithms.base import Trace
from subgoal.worlds.core import World
from subgoal.worlds.render import GOAL_RGB, Renderer, subgoal_colour


def moved_by_hand(world: World, poses) -> np.ndarray:
    """For each pair of consecutive poses, whether no action leads from the first to the second:
    RCRL moves the agent by hand (onto a proposed start, back to an older one), and those moves
    are neither steps nor drawn as walked."""
    poses = np.asarray(poses)
    stepped = (world.next_pose[poses[:-1]] == poses[1:, None]).any(axis=1)
    return ~stepped & (poses[:-1] != poses[1:])


def draw_path(world: World, trace: Trace, out: Path, tile: int = 32) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    renderer = Renderer(world.layout.walls, tile)
    img = renderer.background.copy()
    fig, ax = plt.subplots(figsize=(6, 6))
    ax.imshow(img)

    def centre(pose_or_goal, is_goal=False):
        x, y = (world.goal_xy(pose_or_goal) if is_goal else world.pose_xyd[pose_or_goal])[:2]
        return (x + 1.5) * tile, (y + 1.5) * tile

    poses = np.asarray(trace.poses)
    moved = moved_by_hand(world, poses)
    walk = np.array([centre(p) for p in poses])
    for i, piece in enumerate(np.split(np.arange(len(poses)), np.flatnonzero(moved) + 1)):
        ax.plot(*walk[piece].T, color="white", lw=1.5, alpha=0.7, label=None if i else "walked")
    for i, k in enumerate(np.flatnonzero(moved)):
        ax.plot(*walk[[k, k + 1]].T, color="white", lw=1, ls=":", alpha=0.8, label=None if i else "moved by hand")
    stops = (trace.solution or [])[1:]
    subgoals = [s for s in dict.fromkeys(sg for st in trace.stacks for sg in st) if s != trace.goal]
    for i, sg in enumerate(subgoals):
        cx, cy = centre(sg, is_goal=True)
        rgb = np.array(subgoal_colour(i, len(subgoals))) / 255
        ax.scatter([cx], [cy], s=260, color=rgb, edgecolors="black", zorder=3)
        ax.text(cx, cy, str(i + 1), ha="center", va="center", fontsize=8, fontweight="bold", zorder=4)
    for p in stops:  # where each low run ended
        cx, cy = centre(p)
        ax.scatter([cx], [cy], s=10, color="black", zorder=2)
    sx, sy = centre(trace.poses[0])
    gx, gy = centre(trace.goal, is_goal=True)
    ax.scatter([sx], [sy], marker="o", s=200, color=(0.16, 0.78, 0.24), edgecolors="black", zorder=3, label="start")
    ax.scatter(
        [gx], [gy], marker="*", s=320, color=np.array(GOAL_RGB) / 255, edgecolors="black", zorder=3, label="goal"
    )
    ax.set_title(
        f"{world.layout.name}: {len(subgoals)} subgoals, {len(poses) - 1 - int(moved.sum())} steps, "
        f"{'success' if trace.success else 'failure'}",
        fontsize=10,
    )
    ax.set_axis_off()
    ax.legend(loc="upper right", fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
