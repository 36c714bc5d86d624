"""The algorithms, by name: their configuration dataclasses, presets and classes."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from subgoal.algorithms.base import Algorithm
from subgoal.algorithms.flat import FlatConfig, FlatDDQN
from subgoal.algorithms.flat_continuous import FlatSACHER, SACHERConfig
from subgoal.algorithms.hierq import HierQ, HierQConfig
from subgoal.algorithms.lrgp import LRGP, LRGPConfig
from subgoal.algorithms.options import paper_values
from subgoal.algorithms.rcrl import RCRL, RCRLConfig
from subgoal.algorithms.rcvl import RCVL, RCVLConfig
from subgoal.algorithms.sorb import SoRB, SoRBConfig
from subgoal.learners.her import HERConfig
from subgoal.worlds.core import World


@dataclass(frozen=True)
class AlgorithmEntry:
    """An algorithm name: how to build its default config and the algorithm itself.

    ``presets`` maps a preset name to dotted overrides of the full run config.
    """

    cls: type[Algorithm]
    default_config: Callable[[], Any]
    presets: dict[str, dict[str, Any]]
    summary: str


# The thesis protocol: Table A.3 networks, the original's raw-integer inputs,
# k = 1 'future' HER including the transition itself, 50k episodes as the thesis's plots.
_FLAT_THESIS = {
    "agent.q.hidden": [128, 128, 128, 128],
    "agent.q.encoding": "raw",
    "protocol.episodes": 50_000,
}
# What the original code did where it differs from the thesis text (docs/reference/original-code.md).
_FLAT_ORIGINAL = {
    "agent.q.hidden": [256, 256],
    "agent.q.encoding": "raw",
    "agent.her.terminal_on_success": False,
}

# Hierarchies: the thesis protocol (Tables A.1-A.4 as written, 50k episodes), and the
# original code's choices where they differ (docs/reference/original-code.md); first the keys where
# the two agree and our defaults do not.
# The algorithms' own options add their thesis values (``option(paper=...)``) to both.
_HIER_PAPERS = {
    "agent.high.updates_per_episode": 5,
    "agent.high.policy_every": 1,
    "agent.low.lr": 3e-4,
    "agent.high.lr": 3e-4,
    "agent.low.encoding": "raw",
    "agent.high.encoding": "raw",
}
_HIER_THESIS = {
    **_HIER_PAPERS,
    "agent.low.hidden": [128, 128, 128, 128],
    "protocol.episodes": 50_000,
}
_HIER_ORIGINAL = {
    **_HIER_PAPERS,
    "agent.low.hidden": [256, 256],
    "agent.her.terminal_on_success": False,
    "agent.mc_variant": "original",
}


def _papers(config_class: type) -> dict[str, dict[str, Any]]:
    """A hierarchy's presets: the thesis's and the original's keys, each with the options' own
    thesis values (``option(paper=...)``)."""
    own = paper_values(config_class())
    return {"thesis": {**_HIER_THESIS, **own}, "original": {**_HIER_ORIGINAL, **own}}


ALGORITHMS: dict[str, AlgorithmEntry] = {
    "ddqn": AlgorithmEntry(
        FlatDDQN,
        lambda: FlatConfig(her=HERConfig(relabels=0)),
        {"default": {}, "thesis": _FLAT_THESIS, "original": _FLAT_ORIGINAL},
        "flat goal-conditioned Double DQN",
    ),
    "ddqn-her": AlgorithmEntry(
        FlatDDQN,
        FlatConfig,
        {"default": {}, "thesis": _FLAT_THESIS, "original": _FLAT_ORIGINAL},
        "flat goal-conditioned Double DQN with hindsight relabelling",
    ),
    "lrgp": AlgorithmEntry(
        LRGP,
        LRGPConfig,
        {"default": {}, **_papers(LRGPConfig), "pose": {"agent.goal_mode": "pose"}},
        "LRGP: SAC proposes subgoals onto a goal stack, DDQN walks them (2-D goals by default)",
    ),
    "rcvl": AlgorithmEntry(
        RCVL,
        RCVLConfig,
        {"default": {}, **_papers(RCVLConfig)},
        "RCVL: subgoals chosen by value from a learned vicinity memory",
    ),
    "rcrl": AlgorithmEntry(
        RCRL,
        RCRLConfig,
        {"default": {}, **_papers(RCRLConfig), "levelled": {"agent.levelled": True}},
        "RCRL: proposed starting states, manual positioning, recursion folding back (--preset levelled: §6.1.2)",
    ),
    "sorb": AlgorithmEntry(
        SoRB,
        SoRBConfig,
        {"default": {}},
        "SoRB: DDQN+HER that plans over its replay buffer's graph at evaluation and test",
    ),
    "sac-her": AlgorithmEntry(
        FlatSACHER,
        SACHERConfig,
        {"default": {}},
        "flat goal-conditioned SAC with hindsight relabelling, for the continuous worlds (PointMaze)",
    ),
    "hierq": AlgorithmEntry(
        HierQ,
        HierQConfig,
        {"default": {}, "three-levels": {"agent.levels": 3}},
        "HierQ: tabular Hierarchical Actor-Critic, 2 or 3 levels of Q-tables over cells (--preset three-levels)",
    ),
}


def register_algorithm(
    name: str,
    cls: type[Algorithm],
    config: Callable[[], Any],
    summary: str,
    presets: dict[str, dict[str, Any]] | None = None,
) -> None:
    """Make an algorithm of your own trainable by name in this process (``subgoal.train``,
    ``subgoal.load``, the CLI's ``main``); study workers and a later process see it once the
    module that registers it is imported there.

    Args:
        name: Its ``--algo`` name; the built-in names are taken.
        cls: An ``Algorithm`` taking ``(world, cfg, seed)``, e.g. a ``HierarchicalAgent`` of new parts.
        config: Builds its default configuration dataclass.
        summary: One line for the listings.
        presets: Named dotted overrides beside ``default``.
    """
    if name in ALGORITHMS:
        raise ValueError(f"algorithm {name!r} is already registered")
    ALGORITHMS[name] = AlgorithmEntry(cls, config, {"default": {}, **(presets or {})}, summary)


def algorithm_entry(name: str) -> AlgorithmEntry:
    if name not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {name!r}; choose one of {', '.join(ALGORITHMS)}")
    return ALGORITHMS[name]


def build_algorithm(name: str, world: World, cfg: Any, seed: int) -> Algorithm:
    return algorithm_entry(name).cls(world, cfg, seed)
