"""Pictures of a world: RGB frames with walls, grid, agent, goal and subgoal stack.

Frames are drawn with numpy on a cached background, so rendering an episode
costs little more than copying an image per step.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np

WALL_RGB = (50, 50, 50)
FLOOR_RGB = (100, 100, 100)
GRID_RGB = (140, 140, 140)
AGENT_RGB = (40, 200, 60)
GOAL_RGB = (60, 110, 230)
# Subgoal stack colours, oldest (nearest the goal) to newest: red -> orange -> pale yellow,
# as the gradient of thesis Fig. 5.1b.
SUBGOAL_RAMP = np.array([(200, 30, 30), (235, 120, 20), (245, 200, 60), (250, 240, 160)], dtype=float)


def subgoal_colour(index: int, count: int) -> tuple[int, int, int]:
    t = 0.0 if count <= 1 else index / (count - 1)
    pos = t * (len(SUBGOAL_RAMP) - 1)
    lo = int(np.floor(pos))
    hi = min(lo + 1, len(SUBGOAL_RAMP) - 1)
    rgb = SUBGOAL_RAMP[lo] + (SUBGOAL_RAMP[hi] - SUBGOAL_RAMP[lo]) * (pos - lo)
    return tuple(int(v) for v in rgb)


@lru_cache(maxsize=8)
def _triangle(tile: int, direction: int, scale: float) -> np.ndarray:
    """Boolean mask of a triangle pointing in ``direction`` (0 right, 1 down, 2 left, 3 up)."""
    c = (np.arange(tile) + 0.5) / tile - 0.5
    u, v = np.meshgrid(c, c)  # u along x, v along y
    # point right by default, then rotate the sampling grid
    for _ in range(direction):
        u, v = v, -u
    h = 0.4 * scale
    return (u >= -h) & (u <= h) & (np.abs(v) <= (h - u) / 2)


def _background(walls: np.ndarray, tile: int) -> np.ndarray:
    h, w = walls.shape
    padded = np.ones((h + 2, w + 2), dtype=bool)
    padded[1:-1, 1:-1] = walls
    img = np.where(padded[..., None], np.array(WALL_RGB, np.uint8), np.array(FLOOR_RGB, np.uint8))
    img = np.repeat(np.repeat(img, tile, axis=0), tile, axis=1).astype(np.uint8)
    floor = ~np.repeat(np.repeat(padded, tile, axis=0), tile, axis=1)
    lines = np.zeros(img.shape[:2], dtype=bool)
    lines[::tile, :] = True
    lines[:, ::tile] = True
    img[lines & floor] = GRID_RGB
    return img


class Renderer:
    """Draws frames of one layout at a fixed tile size."""

    TILE = 32

    def __init__(self, walls: np.ndarray, tile: int = TILE):
        self.tile = tile
        self.background = _background(walls, tile)

    def _cell(self, img: np.ndarray, x: int, y: int) -> np.ndarray:
        t = self.tile
        return img[(y + 1) * t + 1 : (y + 2) * t, (x + 1) * t + 1 : (x + 2) * t]

    def _mark(self, img, coords, rgb, fill: bool) -> None:
        view = self._cell(img, coords[0], coords[1])
        if fill:
            view[:] = rgb
            if len(coords) == 3:  # pose goal: show the required direction
                mask = _triangle(self.tile - 1, int(coords[2]), 0.6)
                view[mask] = (255, 255, 255)
        else:
            mask = _triangle(self.tile - 1, int(coords[2]), 1.0)
            view[mask] = rgb

    def frame(self, agent, goal=None, subgoals=()) -> np.ndarray:
        """An RGB frame. ``agent`` is (x, y, dir); ``goal`` and ``subgoals`` are coordinates,
        subgoals ordered as the stack (first pushed first)."""
        img = self.background.copy()
        if goal is not None:
            self._mark(img, goal, GOAL_RGB, fill=True)
        for i, sg in enumerate(subgoals):
            self._mark(img, sg, subgoal_colour(i, len(subgoals)), fill=True)
        self._mark(img, agent, AGENT_RGB, fill=False)
        return img


def save_png(frame: np.ndarray, path: str | Path) -> None:
    from PIL import Image

    Image.fromarray(frame).save(path)


def save_gif(frames: list[np.ndarray], path: str | Path, fps: int = 6) -> None:
    from PIL import Image

    if not frames:
        raise ValueError("no frames to save")
    images = [Image.fromarray(f) for f in frames]
    images[0].save(path, save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)
