"""Generated mazes: perfect (one path between any two cells) and braided (no dead ends, so loops),
of any odd size, from a seed.

The maze's rooms are the cells with both coordinates even; a carved passage frees the cell
between two rooms. As every layout, the outer wall lies outside the coordinate range, so an odd
size keeps rooms on all four borders. The generator is a randomised depth-first search (long,
winding corridors: hard for flat exploration); braiding then opens, for every dead end, the wall
to a neighbouring room it is not yet joined to, the neighbour drawn from the same seed.
"""

from __future__ import annotations

import re

import numpy as np

from subgoal.worlds.layout import FREE, WALL
from subgoal.worlds.limits import WorldTooLarge, check_bytes_fit, world_bytes

MAZE_NAME = re.compile(r"(?P<kind>Maze|BraidMaze)-(?P<width>\d+)x(?P<height>\d+)-s(?P<seed>\d+)")
MIN_SIZE = 5
STEPS = ((2, 0), (-2, 0), (0, 2), (0, -2))
# The generator carves about 100,000 rooms a second; a world of a million rooms (2001x2001) is
# already far beyond what any algorithm's tables fit in memory, and beyond it generation alone takes minutes.
MAX_ROOMS = 1_002_001


def check_maze(width: int, height: int, seed: int) -> None:
    """Refuse a maze name from its size alone, before anything is generated or allocated."""
    for name, n in (("width", width), ("height", height)):
        if n < MIN_SIZE or n % 2 == 0:
            raise ValueError(f"a maze's {name} must be odd and at least {MIN_SIZE}, got {n}")
    if not 0 <= seed < 2**32:
        raise ValueError(f"a maze's seed must be from 0 to 2^32 - 1, got {seed}")
    rooms = ((width + 1) // 2) * ((height + 1) // 2)
    if rooms > MAX_ROOMS:
        raise WorldTooLarge(
            f"maze {width}x{height} has {rooms:,} rooms: generating it would take about {rooms / 1e5:,.0f} s "
            f"and no algorithm's tables would fit; the limit is {MAX_ROOMS:,} rooms (2001x2001)"
        )
    free = 2 * rooms  # the rooms and about as many passages between them
    check_bytes_fit(f"maze {width}x{height}", world_bytes(free) + 3 * width * height, "its world's tables")


def maze_walls(width: int, height: int, seed: int, braid: bool = False) -> np.ndarray:
    """(height, width) bool array, True a wall."""
    check_maze(width, height, seed)
    rng = np.random.default_rng(seed)
    walls = np.ones((height, width), dtype=bool)
    walls[0::2, 0::2] = False
    visited = np.zeros_like(walls)
    stack = [(0, 0)]
    visited[0, 0] = True
    while stack:
        y, x = stack[-1]
        fresh = [
            (y + dy, x + dx)
            for dy, dx in STEPS
            if 0 <= y + dy < height and 0 <= x + dx < width and not visited[y + dy, x + dx]
        ]
        if not fresh:
            stack.pop()
            continue
        ny, nx = fresh[rng.integers(len(fresh))]
        walls[(y + ny) // 2, (x + nx) // 2] = False
        visited[ny, nx] = True
        stack.append((ny, nx))
    if braid:
        _braid(walls, rng)
    return walls


def _open_sides(walls: np.ndarray, y: int, x: int) -> list[tuple[int, int]]:
    """The rooms a room is joined to, and the closed walls to the others: (dy, dx) steps."""
    height, width = walls.shape
    return [
        (dy, dx)
        for dy, dx in STEPS
        if 0 <= y + dy < height and 0 <= x + dx < width and not walls[y + dy // 2, x + dx // 2]
    ]


def _braid(walls: np.ndarray, rng: np.random.Generator) -> None:
    height, width = walls.shape
    for y in range(0, height, 2):
        for x in range(0, width, 2):
            if len(_open_sides(walls, y, x)) != 1:
                continue
            closed = [
                (dy, dx)
                for dy, dx in STEPS
                if 0 <= y + dy < height and 0 <= x + dx < width and walls[y + dy // 2, x + dx // 2]
            ]
            dy, dx = closed[rng.integers(len(closed))]
            walls[y + dy // 2, x + dx // 2] = False


def maze_map(name: str) -> str:
    """The ASCII map of a maze name such as ``Maze-21x21-s3`` or ``BraidMaze-21x21-s3``."""
    match = MAZE_NAME.fullmatch(name)
    if match is None:
        raise ValueError(f"{name!r} is not a maze name (Maze-WxH-sSEED or BraidMaze-WxH-sSEED, W and H odd)")
    walls = maze_walls(
        int(match["width"]), int(match["height"]), int(match["seed"]), braid=match["kind"] == "BraidMaze"
    )
    return "\n".join("".join(WALL if w else FREE for w in row) for row in walls)
