"""Defaults that follow the world's size: one rule, from the length of the world's longest path.

The thesis tuned its horizons and the step limit on FourRooms-15x15, whose longest shortest path
between two cells is 28 moves (``Layout.cell_diameter``). A world whose longest path is D moves has
the scale k = max(1, D / 28). Every algorithm's episodes get the step limit ceil(120 k) where it
exceeds the world's own 4 (width + height); each algorithm then adds its own defaults for that k
(``Algorithm.sized_defaults``: the hierarchies' H_h, RCVL's long-world decisions).

Worlds no longer than FourRooms-15x15 keep every default (k = 1). ``--preset thesis`` and
``--preset original`` are never sized: they are the thesis's and the original's values on any
world. A preset's own keys, a config file and ``--set`` override the rule. The path length is a
property of the map, used for sizing only, never for a decision.
"""

from __future__ import annotations

import math
from typing import Any

from subgoal.algorithms.base import Algorithm
from subgoal.worlds import Layout
from subgoal.worlds.point_maze import is_point_maze

REFERENCE_DIAMETER = 28  # FourRooms-15x15, the world of Tables A.1-A.4
REFERENCE_STEP_LIMIT = 120  # FourRooms-15x15's 4 * (15 + 15)
UNSIZED_PRESETS = ("thesis", "original")


def scale(layout: Layout) -> float:
    """k: how many times longer the world's longest path is than FourRooms-15x15's (at least 1)."""
    return max(1.0, layout.cell_diameter() / REFERENCE_DIAMETER)


def sized_defaults(layout: Layout, algorithm: type[Algorithm]) -> dict[str, Any]:
    """The rule's dotted keys for an algorithm in a world: empty where the world is no longer than
    FourRooms-15x15."""
    k = scale(layout)
    if k == 1.0:
        return {}
    sized = algorithm.sized_defaults(k)
    step_limit = math.ceil(REFERENCE_STEP_LIMIT * k)
    if step_limit > layout.step_limit:
        sized["protocol.max_episode_steps"] = step_limit
    return sized


def describe_sizing(layout: Layout, cfg, sized: dict[str, Any]) -> str | None:
    """One line for the start of a run: which keys the rule set (and kept: an override wins) and why."""
    from subgoal.experiments.config import dotted_get

    kept = {key: value for key, value in sized.items() if dotted_get(cfg, key) == value}
    if not kept:
        return None
    keys = ", ".join(f"{key}={value}" for key, value in kept.items())
    if is_point_maze(layout.name):
        return (
            f"{layout.name} is a continuous world, so the algorithm's own defaults there set {keys} (`--set` overrides)"
        )
    return (
        f"{layout.name}'s longest path is {scale(layout):.2f} times FourRooms-15x15's, so the size rule set {keys} "
        "(`--explain` says what each means; `--set` overrides)"
    )
