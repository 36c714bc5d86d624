"""World names: the catalogue, Gymnasium registration and name resolution.

Every world has a short name (``FourRooms-15x15``), a Gymnasium id in the
``subgoal`` namespace (``subgoal/FourRooms-15x15-v0``) and, for the worlds of
the original Simple-MiniGrid package, its original id
(``Simple-MiniGrid-FourRooms-15x15-v0``). A path to an ASCII map file is a
world too.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import gymnasium as gym

from subgoal.errors import UsageError
from subgoal.worlds.families import room_grid_from_name, spiral_map
from subgoal.worlds.layout import Layout, empty_map, four_rooms_map, rooms_map
from subgoal.worlds.mazes import MAZE_NAME, check_maze, maze_map
from subgoal.worlds.point_maze import GIANT, NATIVE, PREFIX, is_point_maze, point_maze_layout, step_limit

NAMESPACE = "subgoal"
ORIGINAL_PREFIX = "Simple-MiniGrid-"


@dataclass(frozen=True)
class WorldSpec:
    """A named world.

    Attributes:
        name: Short name, e.g. ``FourRooms-15x15``.
        make_map: Builds the ASCII map.
        original: Whether the original Simple-MiniGrid package registered it.
        note: What a user should know (e.g. a nominal size that differs).
    """

    name: str
    make_map: Callable[[], str]
    original: bool = False
    note: str = ""

    @property
    def gym_id(self) -> str:
        return f"{NAMESPACE}/{self.name}-v0"

    @property
    def original_id(self) -> str | None:
        return f"{ORIGINAL_PREFIX}{self.name}-v0" if self.original else None

    def layout(self) -> Layout:
        return _layout(self.name)


def _catalogue() -> dict[str, WorldSpec]:
    specs: list[WorldSpec] = []
    for n in (5, 10, 15, 20, 25):
        specs.append(WorldSpec(f"Empty-{n}x{n}", lambda n=n: empty_map(n), original=True))
    # The original registers "10x10" and "20x20" FourRooms with grid sizes 9 and 19
    # (an odd size keeps the interior walls centred); we keep its names and its worlds.
    for nominal, real in ((5, 5), (10, 9), (15, 15), (20, 19), (25, 25)):
        note = f"really {real}x{real}, as in the original package" if nominal != real else ""
        specs.append(
            WorldSpec(f"FourRooms-{nominal}x{nominal}", lambda r=real: four_rooms_map(r), original=True, note=note)
        )
    for n in (31, 51, 101):
        specs.append(WorldSpec(f"FourRooms-{n}x{n}", lambda n=n: four_rooms_map(n), note="beyond the thesis"))
    for n in (17, 23):
        specs.append(WorldSpec(f"NineRooms-{n}x{n}", lambda n=n: rooms_map(n, 3), note="beyond the thesis"))
    for n in (15, 21, 31):
        specs.append(
            WorldSpec(f"Spiral-{n}x{n}", lambda n=n: spiral_map(n), note="one winding corridor, beyond the thesis")
        )
    for k in range(3):
        name = f"RoomGrid-23x23-s{k}"
        specs.append(
            WorldSpec(
                name, lambda name=name: room_grid_from_name(name), note="4x4 rooms, random doors, beyond the thesis"
            )
        )
    note = "generated: any odd size and seed, Maze-WxH-sSEED (perfect) or BraidMaze-WxH-sSEED (no dead ends)"
    for name in ("Maze-11x11-s0", *(f"{kind}-21x21-s{k}" for kind in ("Maze", "BraidMaze") for k in range(3))):
        specs.append(WorldSpec(name, lambda name=name: maze_map(name), note=note))
    return {s.name: s for s in specs}


WORLDS: dict[str, WorldSpec] = _catalogue()


@cache
def _layout(name: str) -> Layout:
    text = WORLDS[name].make_map() if name in WORLDS else maze_map(name)
    return Layout.from_ascii(text, name=name)


# A slippery world: any registered world's name with -slipNN, every action replaced with probability NN%.
SLIP_SUFFIX = re.compile(r"(?P<base>.+)-slip(?P<percent>[1-9][0-9]?)")


def split_slip(name: str) -> tuple[str, float]:
    """A world name without its ``-slipNN`` suffix, and the slip probability it names (0 without)."""
    match = SLIP_SUFFIX.fullmatch(name)
    return (match["base"], int(match["percent"]) / 100) if match else (name, 0.0)


def world_slip(name: str) -> float:
    """The slip probability of a world name (0 for a deterministic world or a map file)."""
    return 0.0 if is_map_path(name) or is_point_maze(name) else split_slip(world_name(name))[1]


def world_name(name: str) -> str:
    """The short name for a short name, a ``subgoal/`` id or an original id (a continuous
    world's name, ``PointMaze_...``, stands as it is)."""
    if is_point_maze(name):
        if name not in NATIVE:
            _point_maze_layout(name)  # a grid world's name or map file behind the prefix, or one line
        return name
    short = name
    if short.startswith(f"{NAMESPACE}/"):
        short = short[len(NAMESPACE) + 1 :]
    elif short.startswith(ORIGINAL_PREFIX):
        short = short[len(ORIGINAL_PREFIX) :]
    if short.endswith("-v0"):
        short = short[:-3]
    base, slip = split_slip(short)
    if slip and not name.startswith(ORIGINAL_PREFIX):
        return f"{world_name(base)}-slip{round(slip * 100)}"
    if short in WORLDS and (not name.startswith(ORIGINAL_PREFIX) or WORLDS[short].original):
        return short
    maze = MAZE_NAME.fullmatch(short)
    if maze and not name.startswith(ORIGINAL_PREFIX):
        check_maze(int(maze["width"]), int(maze["height"]), int(maze["seed"]))
        return short
    close = difflib.get_close_matches(short, list(WORLDS), n=3)
    hint = f"; did you mean {', '.join(close)}?" if close else "; `subgoal envs` lists them"
    raise ValueError(f"unknown world {name!r}{hint}")


def is_map_path(name: str) -> bool:
    """Whether a world name is a path to an ASCII map file rather than a registered name."""
    return not is_point_maze(name) and (name.endswith(".txt") or Path(name).is_file())


def resolve_layout(name: str) -> Layout:
    """A layout from any world name, or from a path to an ASCII map file."""
    if is_map_path(name):
        return Layout.from_file(name)
    if is_point_maze(name):
        return _point_maze_layout(name)
    return _layout(split_slip(world_name(name))[0])


def _point_maze_layout(name: str) -> Layout:
    if name in NATIVE:
        return point_maze_layout(name)
    try:
        grid = resolve_layout(name[len(PREFIX) :])
    except ValueError as exc:
        raise UsageError(f"unknown continuous world {name!r}: {exc}") from None
    return point_maze_layout(name, grid)


def continuous_worlds() -> list[tuple[str, int, int, str]]:
    """The listed continuous worlds: name, free cells, step limit, note (needs the extra)."""
    rows = []
    for name in (*NATIVE, GIANT):
        layout = resolve_layout(name)
        note = "Gymnasium-Robotics" if name in NATIVE else "ours: a braid maze as large as the giant mazes"
        rows.append((name, int((~layout.walls).sum()), step_limit(layout), note))
    return rows


def register_world(name: str) -> str:
    """Register any world with Gymnasium and return its id: a name (a generated maze of any size
    and seed, say) as ``subgoal/NAME-v0``, a map file as ``subgoal/FILENAME-v0`` (``mymap.txt`` gives
    ``subgoal/mymap.txt-v0``). Two different map files of one file name cannot both be registered."""
    if is_map_path(name):
        path = Path(name).resolve()
        Layout.from_file(path)  # refuse a bad map here, not at the first gym.make
        gym_id, world = f"{NAMESPACE}/{path.name}-v0", str(path)
    else:
        world = world_name(name)
        gym_id = f"{NAMESPACE}/{world}-v0"
    if gym_id in gym.registry:
        registered = gym.registry[gym_id].kwargs.get("world")
        if registered != world:
            raise ValueError(f"{gym_id} is already registered for {registered}; rename the map file {name!r}")
        return gym_id
    gym.register(gym_id, entry_point=make_env, kwargs={"world": world})
    return gym_id


def make_env(world: str, **kwargs) -> gym.Env:
    """The environment behind a registered id (Gymnasium's entry point)."""
    from subgoal.worlds.env import GridEnv

    kwargs.setdefault("slip", world_slip(world))
    return GridEnv(resolve_layout(world), **kwargs)


def register_all() -> None:
    """Register every world with Gymnasium, under our ids and the original ones."""
    for spec in WORLDS.values():
        if spec.gym_id not in gym.registry:
            gym.register(spec.gym_id, entry_point=make_env, kwargs={"world": spec.name})
        # The original package's environment had position goals (direction ignored).
        if spec.original_id and spec.original_id not in gym.registry:
            gym.register(spec.original_id, entry_point=make_env, kwargs={"world": spec.name, "goal_mode": "position"})
