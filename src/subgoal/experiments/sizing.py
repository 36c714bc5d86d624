"""Defaults that follow the world's size: one rule, from the length of the world's longest path.

The thesis tuned its horizons and the step limit on FourRooms-15x15, whose longest shortest path
between two cells is 28 moves (``Layout.cell_diameter``). A world whose longest path is D moves has
the scale k = max(1, D / 28), and its defaults become

    agent.high_horizon          = ceil(15 k)                 hierarchies: H_h proposals cover k
                                                             times the path (Table A.2: 15)
    agent.test_budget_factor    = 2                          hierarchies, greedy episodes only: the
                                                             backward chains of a longer world
                                                             need about twice H_h at test
    protocol.max_episode_steps  = ceil(120 k) where it exceeds the world's own 4 (width + height)
    agent.memory_search         = test                       RCVL, greedy episodes only: the
    agent.step_tiebreak_margin  = 4                          critic cannot rank a far target's
    agent.retry_loops           = true                       candidates (the memory's closest
                                                             ones go by the low level's step
                                                             estimates instead), and a greedy
                                                             episode can go round a loop until
                                                             its budget is spent
                                                             (docs/fidelity.md rows 44-45)
    agent.her.window            = 16                         RCVL: the low level's hindsight goals
                                                             among the next 16 transitions (4 H_l),
                                                             within reach of its runs (row 46)
    agent.low_break_loops       = true                       RCVL, greedy episodes only: a low run
                                                             back on a pose it has stood on takes
                                                             an action not yet taken there (row 47)
    agent.low.gamma             = 0.98                       RCVL: the low level discounts, which
                                                             bounds the values of far hindsight
                                                             goals; undiscounted, they reached
                                                             -300 and a maze's low runs missed
                                                             targets one step away (row 48)

Worlds no longer than FourRooms-15x15 keep every default (k = 1). ``--preset thesis`` and
``--preset original`` are never sized: they are the thesis's and the original's values on any
world. A preset's own keys, a config file and ``--set`` override the rule. The path length is a
property of the map, used for sizing only, never for a decision.
"""

from __future__ import annotations

import math
from typing import Any

from subgoal.worlds import Layout

REFERENCE_DIAMETER = 28  # FourRooms-15x15, the world of Tables A.1-A.4
REFERENCE_HIGH_HORIZON = 15  # Table A.2
REFERENCE_STEP_LIMIT = 120  # FourRooms-15x15's 4 * (15 + 15)
# FourRooms-31x31, RCVL at 25k on their own test draws (benchmarks/proposal_budget.py): seed 0 of
# session 9, 0.974 with H_h = 33 proposals, 0.998 with 66; then, held out, the scale study's three
# seeds, 0.976-0.981 with 33, 0.999-1.000 with 66 (results/runs/long-horizons/probes)
TEST_BUDGET_FACTOR = 2
# Measured on a braided 21x21 maze and FourRooms-31x31 (docs/fidelity.md rows 44-48), the margin chosen
# on held-out test draws. The decisions act at test time only; the window and the discount change training.
LONG_WORLD_RCVL = {
    "agent.memory_search": "test",
    "agent.step_tiebreak_margin": 4.0,
    "agent.retry_loops": True,
    "agent.her.window": 16,
    "agent.low_break_loops": True,
    "agent.low.gamma": 0.98,
}
UNSIZED_PRESETS = ("thesis", "original")


def scale(layout: Layout) -> float:
    """k: how many times longer the world's longest path is than FourRooms-15x15's (at least 1)."""
    return max(1.0, layout.cell_diameter() / REFERENCE_DIAMETER)


def sized_defaults(layout: Layout, algo: str, hierarchical: bool) -> dict[str, Any]:
    """The rule's dotted keys for an algorithm in a world: empty where the world is no longer than
    FourRooms-15x15."""
    k = scale(layout)
    if k == 1.0:
        return {}
    sized: dict[str, Any] = dict(LONG_WORLD_RCVL) if algo == "rcvl" else {}
    if hierarchical:
        sized["agent.high_horizon"] = math.ceil(REFERENCE_HIGH_HORIZON * k)
        sized["agent.test_budget_factor"] = TEST_BUDGET_FACTOR
    step_limit = math.ceil(REFERENCE_STEP_LIMIT * k)
    if step_limit > layout.step_limit:
        sized["protocol.max_episode_steps"] = step_limit
    return sized
