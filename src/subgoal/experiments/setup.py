"""Resolving a run configuration from defaults, presets, files and overrides."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from subgoal.algorithms import algorithm_entry
from subgoal.algorithms.options import legacy_values
from subgoal.errors import UsageError
from subgoal.experiments.config import TrainConfig, apply, dotted_to_nested, load_yaml
from subgoal.experiments.sizing import UNSIZED_PRESETS, sized_defaults
from subgoal.worlds import is_map_path, resolve_layout, world_name
from subgoal.worlds.layout import Layout
from subgoal.worlds.point_maze import is_point_maze


def canonical_env(name: str) -> str:
    """Short world name, or the map file path as given."""
    if is_map_path(name):
        Layout.from_file(name)  # refuse a malformed map before anything runs
        return name
    return world_name(name)


def usable_cores() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def machine_defaults(cfg: TrainConfig, hierarchical: bool) -> dict[str, Any]:
    """The defaults of a run that has the machine to itself: a hierarchy on the CPU with a second
    core runs its low level's gradient steps there (``protocol.update_process``; the same run,
    about 1.5x sooner: README, performance)."""
    if is_point_maze(cfg.env):  # the continuous low level learns in the agent's process
        return {}
    low = getattr(cfg.agent, "low", None)
    if hierarchical and usable_cores() >= 2 and low is not None and low.device == "cpu":
        return {"protocol.update_process": True}
    return {}


def resolve_config(
    algo: str,
    preset: str = "default",
    files: list[Path] | tuple = (),
    overrides: dict | None = None,
    episodes: int | None = None,
    alone: bool = False,
    **flags: Any,
) -> TrainConfig:
    """Defaults -> the world's sized defaults (``sizing.py``; not for the thesis and original
    presets) and, for a run ``alone`` on the machine (``subgoal train``, ``subgoal.train``; not a
    study's trials), the machine's -> preset -> YAML files -> overrides (nested dict) -> explicit
    flags (``episodes`` is ``protocol.episodes``)."""
    entry = algorithm_entry(algo)
    if preset not in entry.presets:
        raise UsageError(f"unknown preset {preset!r} for {algo}; choose one of {', '.join(entry.presets)}")

    def layered(derived: dict[str, Any]) -> TrainConfig:
        cfg = TrainConfig(algo=algo, agent=entry.default_config())
        apply(cfg, dotted_to_nested(derived))
        apply(cfg, dotted_to_nested(entry.presets[preset]))
        for path in files:
            data = load_yaml(path)
            if "algo" in data and data.pop("algo") != algo:
                raise UsageError(f"config file {str(path)!r} is for another algorithm")
            apply(cfg, data)
        if overrides:
            if "algo" in overrides:
                raise UsageError("the algorithm is chosen with --algo, not --set")
            apply(cfg, overrides)
        apply(cfg, {k: v for k, v in flags.items() if v is not None})
        if episodes is not None:
            apply(cfg, {"protocol": {"episodes": episodes}})
        return cfg

    cfg = layered({})
    derived = sized_keys(cfg, preset)
    if alone:
        derived |= machine_defaults(cfg, entry.cls.hierarchical)
    if derived:  # the world and device are known only once everything is read: read it again over them
        cfg = layered(derived)
    cfg.env = canonical_env(cfg.env)
    kind = "continuous" if is_point_maze(cfg.env) else "grid"
    if kind not in entry.cls.kinds:
        raise UsageError(
            f"{algo} runs on {' and '.join(entry.cls.kinds)} worlds, and {cfg.env} is a {kind} world "
            "(`subgoal envs` lists both kinds)"
        )
    try:
        cfg.validate()
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    return cfg


def sized_keys(cfg: TrainConfig, preset: str) -> dict[str, Any]:
    """The keys the size rule gives a resolved configuration's algorithm in its world (before overrides)."""
    if is_point_maze(cfg.env):  # a continuous world's step limit is its own
        return algorithm_entry(cfg.algo).cls.continuous_defaults()
    if preset in UNSIZED_PRESETS:
        return {}
    return sized_defaults(resolve_layout(cfg.env), algorithm_entry(cfg.algo).cls)


def default_run_dir(cfg: TrainConfig) -> Path:
    """Where a run goes unless told: ``runs/ALGO-WORLD-sSEED`` (the command line's and the API's)."""
    return Path("runs") / f"{cfg.algo}-{Path(cfg.env).stem}-s{cfg.seed}"


def load_run_config(run_dir: Path) -> TrainConfig:
    path = Path(run_dir) / "config.yaml"
    if not path.is_file():
        raise UsageError(f"{str(run_dir)!r} is not a run directory (no config.yaml)")
    data = load_yaml(path)
    algo = data.pop("algo", None)
    if not isinstance(algo, str):
        raise UsageError(f"{str(path)!r} names no algorithm")
    entry = algorithm_entry(algo)
    cfg = TrainConfig(algo=algo, agent=entry.default_config())
    saved_agent = data.get("agent") if isinstance(data.get("agent"), dict) else {}
    # a key the saved config lacks was added after the run: it ran with the option's legacy value, not today's default
    legacy = {k: v for k, v in legacy_values(cfg.agent).items() if k not in saved_agent}
    apply(cfg, {"agent": legacy})
    apply(cfg, data)
    cfg.validate()
    return cfg
