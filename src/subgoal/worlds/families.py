"""Two families of worlds of our own, on which no option of any algorithm was chosen.

- ``Spiral-NxN``: one corridor winding from the outer corner to the centre, walls one cell thick.
  No shortcut and no loop: the longest path is nearly every free cell, so a long horizon with
  nothing to explore but the way forward and back.
- ``RoomGrid-NxN-sSEED``: a 4 x 4 grid of rooms whose doors lie at random places along their
  walls; the doors join the rooms as a random spanning tree, and each remaining wall between two
  rooms gets a door with probability 0.3, so some routes loop and others dead-end.
"""

from __future__ import annotations

import re

import numpy as np

from subgoal.worlds.layout import FREE, WALL

ROOM_GRID_NAME = re.compile(r"RoomGrid-(?P<size>\d+)x(?P=size)-s(?P<seed>\d+)")
ROOMS_PER_SIDE = 4
EXTRA_DOOR = 0.3


def _ascii(walls: np.ndarray) -> str:
    return "\n".join("".join(WALL if w else FREE for w in row) for row in walls)


def spiral_map(size: int) -> str:
    """A clockwise spiral corridor of an odd ``size``: ring k is the square border at offset 2k,
    blocked just below its top-left corner and joined from there to ring k + 1's corner."""
    if size < 5 or size % 2 == 0:
        raise ValueError(f"a spiral's size must be odd and at least 5, got {size}")
    walls = np.ones((size, size), dtype=bool)
    k = 0
    while 2 * k <= size - 1 - 2 * k:
        lo, hi = 2 * k, size - 1 - 2 * k
        walls[lo, lo : hi + 1] = walls[hi, lo : hi + 1] = False
        walls[lo : hi + 1, lo] = walls[lo : hi + 1, hi] = False
        if hi - lo >= 2:
            walls[lo + 1, lo] = True  # the ring no longer closes: it is a path from (lo, lo) to (lo, lo + 2)
        if lo + 2 <= size - 3 - 2 * k:  # a ring inside: step through the wall between them
            walls[lo + 2, lo + 1] = False
        k += 1
    return _ascii(walls)


def room_grid_map(size: int, seed: int) -> str:
    """A ``ROOMS_PER_SIDE``-square grid of rooms with randomly placed doors (see the module)."""
    n = ROOMS_PER_SIDE
    if (size + 1) % n or (size + 1) // n < 3:
        raise ValueError(f"a room grid's size + 1 must be a multiple of {n} with rooms of 2 cells or more, got {size}")
    rng = np.random.default_rng(seed)
    span = (size + 1) // n
    walls = np.zeros((size, size), dtype=bool)
    for k in range(1, n):
        walls[:, k * span - 1] = walls[k * span - 1, :] = True
    # the walls between neighbouring rooms, as (room, room, wall index, vertical?)
    sides = [((r, c), (r, c + 1)) for r in range(n) for c in range(n - 1)]
    sides += [((r, c), (r + 1, c)) for r in range(n - 1) for c in range(n)]
    order = rng.permutation(len(sides))
    group = {(r, c): (r, c) for r in range(n) for c in range(n)}

    def root(room):
        while group[room] != room:
            room = group[room]
        return room

    for i in order.tolist():  # Kruskal's spanning tree over a random order, then the extra doors
        a, b = sides[i]
        joins = root(a) != root(b)
        if joins:
            group[root(a)] = root(b)
        if joins or rng.random() < EXTRA_DOOR:
            (r, c), (r2, _) = a, b
            along = int(rng.integers(span - 1))
            if r == r2:  # side by side: a door in the vertical wall between them
                walls[r * span + along, (c + 1) * span - 1] = False
            else:
                walls[(r + 1) * span - 1, c * span + along] = False
    return _ascii(walls)


def room_grid_from_name(name: str) -> str:
    match = ROOM_GRID_NAME.fullmatch(name)
    if match is None:
        raise ValueError(f"{name!r} is not a room grid name (RoomGrid-NxN-sSEED)")
    return room_grid_map(int(match["size"]), int(match["seed"]))
