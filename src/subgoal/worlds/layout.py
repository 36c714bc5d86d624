"""Grid layouts: ASCII maps and the generators of the thesis's worlds.

A layout is the walkable coordinate range of a world. As in the original
Simple-MiniGrid, the outer walls lie *outside* that range: a 15x15 layout has
x, y in 0..14 and everything beyond is wall. Coordinates have the origin at
the top left with y pointing down.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from subgoal.errors import UsageError
from subgoal.inputs import MAP_BYTES, read_bounded_text

WALL = "#"
FREE = "."


@dataclass(frozen=True, eq=False)
class Layout:
    """A rectangular grid of wall and free cells.

    Attributes:
        name: Human-readable name, used in messages and pictures.
        walls: Boolean array of shape (height, width); True marks a wall.
    """

    name: str
    walls: np.ndarray

    def __post_init__(self) -> None:
        walls = np.asarray(self.walls, dtype=bool)
        walls.setflags(write=False)
        object.__setattr__(self, "walls", walls)
        if walls.ndim != 2 or walls.size == 0:
            raise ValueError(f"layout {self.name!r}: the map must be a non-empty 2-D grid")
        if walls.all():
            raise ValueError(f"layout {self.name!r}: the map has no free cell")
        unreachable = _unreachable_cells(walls)
        if unreachable:
            shown = ", ".join(f"({x},{y})" for x, y in unreachable[:5])
            more = f" and {len(unreachable) - 5} more" if len(unreachable) > 5 else ""
            raise ValueError(
                f"layout {self.name!r}: {len(unreachable)} free cells cannot be reached from the others: {shown}{more}"
            )

    @property
    def width(self) -> int:
        return int(self.walls.shape[1])

    @property
    def height(self) -> int:
        return int(self.walls.shape[0])

    @property
    def step_limit(self) -> int:
        """The original package's truncation limit of an episode: 4 * (width + height), 120 at 15x15."""
        return 4 * (self.width + self.height)

    def is_free(self, x: int, y: int) -> bool:
        return 0 <= x < self.width and 0 <= y < self.height and not self.walls[y, x]

    def cell_diameter(self, sweeps: int = 4) -> int:
        """The longest shortest path between two free cells, in moves between neighbours (turns not
        counted), by BFS sweeps each from the farthest cell of the one before: exact on trees (the
        perfect mazes) and on the rooms worlds here, a lower bound in general. A property of the
        map, for sizing defaults; it costs a few BFS, not the oracle's all pairs."""
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import shortest_path

        free = ~self.walls
        index = np.full(self.walls.shape, -1, dtype=np.int64)
        index[free] = np.arange(int(free.sum()))
        right = free[:, :-1] & free[:, 1:]
        down = free[:-1, :] & free[1:, :]
        a = np.concatenate([index[:, :-1][right], index[:-1, :][down]])
        b = np.concatenate([index[:, 1:][right], index[1:, :][down]])
        n = int(free.sum())
        graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n)).tocsr()
        start, longest = 0, 0
        for _ in range(sweeps):
            dist = shortest_path(graph, directed=False, unweighted=True, indices=[start])[0]
            start = int(np.argmax(dist))
            longest = max(longest, int(dist[start]))
        return longest

    @classmethod
    def from_ascii(cls, text: str, name: str = "custom") -> Layout:
        """Parse a map of '#' (wall) and '.' (free), one row per line.

        Blank leading and trailing lines and trailing whitespace are ignored.
        """
        rows = [line.rstrip() for line in text.removeprefix("\ufeff").strip("\n").splitlines()]
        while rows and not rows[-1]:
            rows.pop()
        if not rows:
            raise ValueError(f"layout {name!r}: the map is empty")
        widths = {len(row) for row in rows}
        if len(widths) != 1:
            raise ValueError(f"layout {name!r}: ragged rows (lengths {sorted(widths)}); every row needs the same width")
        for y, row in enumerate(rows):
            bad = set(row) - {WALL, FREE}
            if bad:
                raise ValueError(f"layout {name!r}: unknown character {sorted(bad)[0]!r} in row {y}; use '#' and '.'")
        walls = np.frombuffer("".join(rows).encode("ascii"), dtype=np.uint8).reshape(len(rows), -1) == ord(WALL)
        return cls(name=name, walls=walls)

    @classmethod
    def from_file(cls, path: str | Path) -> Layout:
        path = Path(path)
        try:
            text = read_bounded_text(path, MAP_BYTES, "map file")
        except UsageError as exc:
            raise ValueError(str(exc)) from None
        return cls.from_ascii(text, name=path.stem)

    def to_ascii(self) -> str:
        return "\n".join("".join(WALL if w else FREE for w in row) for row in self.walls) + "\n"

    def sha256(self) -> str:
        """The map's fingerprint: equal for equal walls, whatever the name."""
        return hashlib.sha256(self.to_ascii().encode()).hexdigest()


def _unreachable_cells(walls: np.ndarray) -> list[tuple[int, int]]:
    """Free cells outside the connected component (4-neighbourhood) of the first free cell."""
    from scipy.ndimage import label

    components, _ = label(~walls)
    first = components[tuple(np.argwhere(~walls)[0])]
    return [(int(x), int(y)) for y, x in np.argwhere(~walls & (components != first))]


def empty_map(size: int) -> str:
    """An open square room."""
    return "\n".join(FREE * size for _ in range(size))


def four_rooms_map(size: int) -> str:
    """The original Simple-MiniGrid FourRooms.

    The original builds a (size+2)-wide grid with its walls, puts the interior
    walls at grid column/row w//2 and the doors at grid w//4 and w-1-w//4, with
    w = size + 2. In our coordinates (outer wall removed) that is wall x = y =
    w//2 - 1 and doors at w//4 - 1 and w - 2 - w//4; at size 15: wall 7, doors 3
    and 11, i.e. (7,3), (7,11), (3,7), (11,7).
    """
    w = size + 2
    wall = w // 2 - 1
    doors = (w // 4 - 1, w - 2 - w // 4)
    grid = [[FREE] * size for _ in range(size)]
    for i in range(size):
        grid[i][wall] = WALL
        grid[wall][i] = WALL
    for d in doors:
        grid[d][wall] = FREE
        grid[wall][d] = FREE
    return "\n".join("".join(row) for row in grid)


def rooms_map(size: int, rooms_per_side: int) -> str:
    """A square of n x n rooms with one door in the middle of every wall segment.

    Not part of the thesis: a harder world with longer shortest paths and more
    bottlenecks. ``size + 1`` must be divisible by ``rooms_per_side``.
    """
    n = rooms_per_side
    if (size + 1) % n:
        raise ValueError(f"rooms: size + 1 = {size + 1} is not divisible by {n}")
    span = (size + 1) // n
    walls_at = [k * span - 1 for k in range(1, n)]
    segments = [(k * span, (k + 1) * span - 2) for k in range(n)]
    grid = [[FREE] * size for _ in range(size)]
    for wall in walls_at:
        for i in range(size):
            grid[i][wall] = WALL
            grid[wall][i] = WALL
    for wall in walls_at:
        for lo, hi in segments:
            door = (lo + hi) // 2
            grid[door][wall] = FREE
            grid[wall][door] = FREE
    return "\n".join("".join(row) for row in grid)
