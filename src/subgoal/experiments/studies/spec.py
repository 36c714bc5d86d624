"""Studies: a YAML grid of algorithms x worlds x parameter values x seeds, expanded
into independent trials, each an ordinary run directory of the training harness.

A study file::

    name: radius                       # required
    description: RCVL vicinity radius (thesis §5.3.1, Table 5.2)
    algos: [rcvl, hierq@three-levels]  # required; NAME@PRESET runs that algorithm with its own preset
    envs: [FourRooms-15x15]            # required
    seeds: 3                           # a count (0..n-1) or a list
    seeds_per_algo: {rcvl: 5}          # optional, overrides seeds per algorithm
    seeds_per_condition: {radius=1: 5} # optional, overrides seeds per grid point (named as claims name it)
    preset: default                    # optional
    episodes: 25000                    # optional
    set: {agent.high_horizon: 15}      # optional, applied to every trial
    algo_set: {lrgp: {...}}            # optional, per algorithm
    env_set: {Empty-15x15: {rcvl: {...}}}
                                       # optional, per world and algorithm (over algo_set)
    grid: {agent.radius: [1, 2, 3]}    # optional, cartesian product of values,
                                       # or a list of points [{agent.radius: 1, agent.symmetric: true}, ...];
                                       # a point's `preset` replaces the study's preset for that point
    thesis: {...}                      # optional, the thesis's figures for the report
    conclusion: "..."                  # optional, the thesis's stated conclusion, quoted in the report
    claims: [...]                      # optional, that conclusion as checks with verdicts (claims.py)
    choose: {lrgp: {agent.retry_stuck: [false, true]}}
                                       # optional, per algorithm: test-time options whose every combination
                                       # each trial validates and tests after training (choose.py); the
                                       # report adds the condition with the combination chosen on validation
    also_test: {sorb: {agent.edges: oracle}}
                                       # optional, per algorithm: test-time settings (a mapping, or a list
                                       # of them) each trial also tests on its test draws after training,
                                       # into test-edges=oracle.json; never chosen, reported beside

Everything is checked (keys, algorithms, worlds, every trial's configuration)
before anything runs.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml

from subgoal.errors import UsageError
from subgoal.experiments.config import TrainConfig, apply_test_options, dotted_to_nested, load_yaml
from subgoal.experiments.studies.choose import combinations
from subgoal.experiments.studies.claims import parse_claims

STUDY_KEYS = {
    "name",
    "description",
    "algos",
    "envs",
    "seeds",
    "seeds_per_algo",
    "seeds_per_condition",
    "preset",
    "episodes",
    "set",
    "algo_set",
    "env_set",
    "grid",
    "thesis",
    "conclusion",
    "claims",
    "choose",
    "also_test",
}


BUNDLED = Path(__file__).resolve().parents[2] / "studies"  # subgoal/studies/*.yaml, shipped with the package

# A study's name is its folder's name under runs/studies: one path component, nothing that climbs out.
STUDY_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,99}")


@dataclass(frozen=True)
class Trial:
    """One run of a study: an algorithm, a world, a grid point and a seed."""

    name: str
    algo: str
    env: str
    seed: int
    preset: str
    episodes: int | None
    overrides: dict = field(hash=False)
    point: tuple = ()  # ((dotted key, value), ...) of the grid
    choose: tuple = field(default=(), hash=False)  # the test-time candidates to sweep: dotted key -> value each
    also_test: tuple = field(default=(), hash=False)  # test-time settings tested after training: dotted key -> value

    @property
    def condition(self) -> str:
        """The trial's name without its seed: runs of one condition are pooled."""
        return self.name.rsplit("-s", 1)[0]

    def config(self) -> TrainConfig:
        from subgoal.experiments.setup import resolve_config

        return resolve_config(
            self.algo,
            preset=self.preset,
            overrides=self.overrides,
            env=self.env,
            seed=self.seed,
            protocol={"episodes": self.episodes} if self.episodes is not None else None,
        )


@dataclass
class Study:
    name: str
    description: str
    trials: list[Trial]
    thesis: dict
    spec: dict
    claims: list = field(default_factory=list)  # claims.Claim


def conditions_of(trials: list[Trial]) -> list[str]:
    """The trials' conditions in the order of the study file."""
    return list(dict.fromkeys(t.condition for t in trials))


def _seeds(value, where: str) -> list[int]:
    if isinstance(value, bool):
        raise UsageError(f"{where} must be a count or a list of integers")
    if isinstance(value, int):
        if value <= 0:
            raise UsageError(f"{where} must be positive, got {value}")
        return list(range(value))
    if isinstance(value, list) and value and all(isinstance(v, int) and not isinstance(v, bool) for v in value):
        if min(value) < 0:
            raise UsageError(f"{where}: seeds must be non-negative, got {min(value)}")
        return value
    raise UsageError(f"{where} must be a positive count or a non-empty list of integers, got {value!r}")


def _slug(value: Any) -> str:
    text = ",".join(map(str, value)) if isinstance(value, list | tuple) else str(value)
    return text.replace("/", "_").replace(" ", "")


def _short_key(key: str) -> str:
    for prefix in ("agent.", "protocol."):
        if key.startswith(prefix):
            return key[len(prefix) :]
    return key


def parse_study(spec: dict, source: str = "study") -> Study:
    """A study from the mapping of a study file; every key, trial configuration and claim checked."""
    algos, envs = _header(spec, source)
    trials = _expand(spec, source, algos, envs, _grid_points(spec, source))
    _refuse_colliding_names(trials, source)
    for trial in trials:  # refuse a bad configuration before any trial runs
        try:
            trial.config()
        except UsageError as exc:
            raise UsageError(f"{source}: trial {trial.name}: {exc}") from None
    conditions = conditions_of(trials)
    thesis = spec.get("thesis") or {}
    if not isinstance(thesis, dict) or any(k not in conditions for k in thesis):
        bad = next((k for k in thesis if k not in conditions), None) if isinstance(thesis, dict) else None
        raise UsageError(
            f"{source}: 'thesis' must map conditions of the study to text"
            + (f"; {bad!r} is none of them ({', '.join(conditions)})" if bad else "")
        )
    claims = parse_claims(spec.get("claims"), conditions, source)
    trials = _with_choices(spec, source, algos, trials)
    trials = _with_extra_tests(spec, source, algos, trials)
    return Study(spec["name"], spec.get("description", ""), trials, thesis, spec, claims)


def _header(spec: dict, source: str) -> tuple[list[str], list[str]]:
    """The checked keys, name, algorithms and worlds of a study file."""
    from subgoal.algorithms import ALGORITHMS
    from subgoal.experiments.setup import canonical_env

    if not isinstance(spec, dict):
        raise UsageError(f"{source}: a study file must hold a mapping")
    unknown = sorted(map(str, set(spec) - STUDY_KEYS))
    if unknown:
        raise UsageError(f"{source}: unknown study key {unknown[0]!r} (known: {', '.join(sorted(STUDY_KEYS))})")
    for key in ("description", "conclusion"):
        if not isinstance(spec.get(key, ""), str):
            raise UsageError(f"{source}: {key} must be text")
    for key in ("name", "algos", "envs"):
        if key not in spec:
            raise UsageError(f"{source}: the study needs {key!r}")
    name = spec["name"]
    if not isinstance(name, str) or not STUDY_NAME.fullmatch(name) or name in (".", ".."):
        raise UsageError(
            f"{source}: the study's name must be one folder name of letters, digits, '.', '_' and '-', got {name!r}"
        )
    algos, envs = spec["algos"], spec["envs"]
    if not isinstance(algos, list) or not algos or not isinstance(envs, list) or not envs:
        raise UsageError(f"{source}: 'algos' and 'envs' must be non-empty lists (an empty grid runs nothing)")
    for entry in algos:
        algo, _, preset = str(entry).partition("@")
        if not isinstance(entry, str) or algo not in ALGORITHMS:
            raise UsageError(f"{source}: unknown algorithm {entry!r}; choose from {', '.join(ALGORITHMS)}")
        if preset and preset not in ALGORITHMS[algo].presets:
            raise UsageError(
                f"{source}: {algo} has no preset {preset!r} (its presets: {', '.join(ALGORITHMS[algo].presets)})"
            )
    if not all(isinstance(e, str) for e in envs):
        raise UsageError(f"{source}: 'envs' must list world names or map files")
    try:
        return algos, [canonical_env(e) for e in envs]
    except ValueError as exc:
        raise UsageError(f"{source}: {exc}") from None


def _grid_points(spec: dict, source: str) -> list[tuple]:
    """The grid's points, each a tuple of (dotted key, value): a product of value lists, or listed points."""
    grid = spec.get("grid", {})
    if "grid" in spec and (grid is None or (isinstance(grid, list | dict) and not grid)):
        raise UsageError(f"{source}: 'grid' is empty: leave it out for one condition, or give it values")
    if isinstance(grid, list):  # explicit grid points
        if not grid or not all(isinstance(p, dict) and p for p in grid):
            raise UsageError(f"{source}: a 'grid' list must hold non-empty mappings of key: value")
        points = [tuple(p.items()) for p in grid]
    elif isinstance(grid, dict) and all(isinstance(v, list) and v for v in grid.values()):
        points = list(itertools.product(*[[(k, v) for v in values] for k, values in grid.items()]))
    else:
        raise UsageError(f"{source}: 'grid' must map keys to non-empty lists of values, or list grid points")
    if not all(isinstance(k, str) for point in points for k, _ in point):
        raise UsageError(f"{source}: a grid's keys must be dotted config keys")
    return points


def _expand(spec: dict, source: str, algos: list[str], envs: list[str], points: list[tuple]) -> list[Trial]:
    """Every trial: algorithms x worlds x grid points x seeds, in the order of the study file."""
    seeds = _seeds(spec.get("seeds", 1), f"{source}: seeds")
    per_algo_spec = spec.get("seeds_per_algo") or {}
    if not isinstance(per_algo_spec, dict):
        raise UsageError(f"{source}: 'seeds_per_algo' must map algorithms to seeds")
    per_algo = {a: _seeds(v, f"{source}: seeds_per_algo.{a}") for a, v in per_algo_spec.items()}
    per_condition_spec = spec.get("seeds_per_condition") or {}
    if not isinstance(per_condition_spec, dict) or not all(isinstance(k, str) for k in per_condition_spec):
        raise UsageError(f"{source}: 'seeds_per_condition' must map grid points (radius=1) to seeds")
    per_condition = {c: _seeds(v, f"{source}: seeds_per_condition.{c}") for c, v in per_condition_spec.items()}
    named_points = set()
    episodes = spec.get("episodes")
    if episodes is not None and (isinstance(episodes, bool) or not isinstance(episodes, int) or episodes <= 0):
        raise UsageError(f"{source}: episodes must be a positive integer, got {episodes!r}")
    common = spec.get("set") or {}
    if not isinstance(common, dict) or not all(isinstance(k, str) for k in common):
        raise UsageError(f"{source}: 'set' must be a mapping of config keys")
    algo_set = _per_algorithm(spec.get("algo_set") or {}, f"{source}: algo_set", algos)
    env_set = _env_set(spec, source, algos, envs)
    trials: list[Trial] = []
    for entry, env, point in itertools.product(algos, envs, points):
        algo, _, own_preset = entry.partition("@")
        settings = {k: v for k, v in point if k != "preset"}
        if own_preset and "preset" in dict(point):
            raise UsageError(f"{source}: {entry} names its preset, so a grid point cannot name another")
        preset = dict(point).get("preset", own_preset or spec.get("preset", "default"))
        if not isinstance(preset, str):
            raise UsageError(f"{source}: a preset must be a name, got {preset!r}")
        own = algo_set.get(entry, algo_set.get(algo, {}))
        on_env = env_set.get(env, {})
        overrides = {**common, **own, **on_env.get(entry, on_env.get(algo, {})), **settings}
        parts = [f"preset={own_preset}"] if own_preset else []
        parts += [f"{_short_key(k)}={_slug(v)}" for k, v in point]
        label = "-".join([algo, Path(env).stem, *parts])
        point_name = "-".join(parts)
        named_points.add(point_name)
        chosen = per_condition.get(point_name, per_algo.get(entry, per_algo.get(algo, seeds)))
        for seed in chosen:
            trials.append(
                Trial(
                    name=f"{label}-s{seed}",
                    algo=algo,
                    env=env,
                    seed=seed,
                    preset=preset,
                    episodes=episodes,
                    overrides=dotted_to_nested(overrides),
                    point=tuple(point),
                )
            )
    unknown = sorted(set(per_condition) - named_points)
    if unknown:
        raise UsageError(f"{source}: seeds_per_condition names {unknown[0]!r}, which is no grid point of the study")
    return trials


def _env_set(spec: dict, source: str, algos: list[str], envs: list[str]) -> dict[str, dict[str, dict]]:
    """``env_set`` checked, its worlds named as ``envs`` names them: world -> algorithm entry -> keys."""
    from subgoal.experiments.setup import canonical_env

    env_set = spec.get("env_set") or {}
    if not isinstance(env_set, dict):
        raise UsageError(f"{source}: 'env_set' must map worlds to algorithms to config keys")
    out = {}
    for env, per_algo in env_set.items():
        try:
            name = canonical_env(env) if isinstance(env, str) else None
        except ValueError:
            name = None
        if name not in envs:
            raise UsageError(f"{source}: env_set.{env}: no such world in the study ({', '.join(envs)})")
        out[name] = _per_algorithm(per_algo, f"{source}: env_set.{env}", algos)
    return out


def _per_algorithm(mapping, where: str, algos: list[str]) -> dict[str, dict]:
    """An ``algo_set``-like mapping checked: study algorithm entries (or their algorithms) to
    mappings of config keys."""
    if not isinstance(mapping, dict) or not all(
        isinstance(keys, dict) and all(isinstance(k, str) for k in keys) for keys in mapping.values()
    ):
        raise UsageError(f"{where} must map algorithms to mappings of config keys")
    names = {*algos, *(entry.partition("@")[0] for entry in algos)}  # an entry, or its algorithm
    unknown = [entry for entry in mapping if entry not in names]
    if unknown:
        raise UsageError(f"{where}.{unknown[0]}: no such algorithm in the study ({', '.join(algos)})")
    return mapping


def _entry_of(trial: Trial, mapping: dict) -> str | None:
    """The study entry of ``mapping`` that names the trial: ``algo@preset`` before ``algo``."""
    return next((e for e in (f"{trial.algo}@{trial.preset}", trial.algo) if e in mapping), None)


def _settings_per_trial(trials: list[Trial], mapping: dict, settings_of, where: str) -> list[tuple]:
    """For each trial, the test-time settings ``settings_of(mapping[entry])`` of its entry, each
    checked as a trained run of that entry takes it."""
    by_entry: dict[str, tuple] = {}
    out = []
    for trial in trials:
        entry = _entry_of(trial, mapping)
        if entry is not None and entry not in by_entry:
            settings = settings_of(mapping[entry])
            for setting in settings:
                try:
                    apply_test_options(trial.config(), dotted_to_nested(setting))
                except UsageError as exc:
                    raise UsageError(f"{where}.{entry}: {exc}") from None
            by_entry[entry] = tuple(settings)
        out.append(by_entry.get(entry, ()))
    return out


def _checked_entries(mapping, key: str, source: str, algos: list[str], shape_ok, shape: str) -> dict:
    if not isinstance(mapping, dict):
        raise UsageError(f"{source}: {key!r} must map algorithms to {shape}")
    for entry, value in mapping.items():
        if entry not in algos:
            raise UsageError(f"{source}: {key}.{entry}: no such algorithm in the study ({', '.join(algos)})")
        if not shape_ok(value):
            raise UsageError(f"{source}: {key}.{entry} must map {shape}")
    return mapping


def _with_choices(spec: dict, source: str, algos: list[str], trials: list[Trial]) -> list[Trial]:
    """The trials, each with the candidates of its algorithm's entry in ``choose`` (checked: test-time
    options of that algorithm, every combination a valid configuration)."""
    choose = _checked_entries(
        spec.get("choose") or {},
        "choose",
        source,
        algos,
        lambda o: isinstance(o, dict) and o and all(isinstance(v, list) and v for v in o.values()),
        "test-time options to non-empty lists of values",
    )

    def candidates(options: dict) -> list[dict]:
        return combinations([[(k, v) for v in values] for k, values in options.items()])

    per_trial = _settings_per_trial(trials, choose, candidates, f"{source}: choose")
    return [replace(t, choose=c) if c else t for t, c in zip(trials, per_trial)]


def extra_test_file(setting: dict) -> str:
    """The file of a trial's test with a test-time setting: ``test-edges=oracle.json``."""
    return "test-" + ",".join(f"{_short_key(k)}={_slug(v)}" for k, v in setting.items()) + ".json"


def _with_extra_tests(spec: dict, source: str, algos: list[str], trials: list[Trial]) -> list[Trial]:
    """The trials, each with the settings of its algorithm's entry in ``also_test`` (a mapping of
    test-time options to one value each, or a list of such mappings)."""

    def is_setting(value) -> bool:
        return isinstance(value, dict) and bool(value) and all(isinstance(k, str) for k in value)

    also = _checked_entries(
        spec.get("also_test") or {},
        "also_test",
        source,
        algos,
        lambda v: is_setting(v) or (isinstance(v, list) and bool(v) and all(map(is_setting, v))),
        "test-time options to one value each (or list such mappings)",
    )
    per_trial = _settings_per_trial(trials, also, lambda v: v if isinstance(v, list) else [v], f"{source}: also_test")
    return [replace(t, also_test=a) if a else t for t, a in zip(trials, per_trial)]


def _refuse_colliding_names(trials: list[Trial], source: str) -> None:
    """Trial names are folders: two trials of one name would share one run (the second never trained,
    the report counting one run twice)."""
    seen: dict[str, Trial] = {}
    for trial in trials:
        other = seen.setdefault(trial.name, trial)
        if other is not trial:
            what = (
                f"{other.env} and {trial.env}"
                if other.env != trial.env
                else f"{dict(other.point)} and {dict(trial.point)}"
                if other.point != trial.point
                else "a grid point given twice"
            )
            raise UsageError(f"{source}: two trials would be named {trial.name} ({what}); make their names differ")


def load_study(path: str | Path) -> Study:
    path = Path(path)
    if not path.is_file():
        bundled = BUNDLED / f"{path.name.removesuffix('.yaml')}.yaml"
        if not bundled.is_file():
            raise UsageError(f"no study file {str(path)!r} (bundled studies: {', '.join(bundled_studies())})")
        path = bundled
    return parse_study(load_yaml(path), path.name)


def bundled_studies() -> list[str]:
    folder = BUNDLED
    return sorted(p.stem for p in folder.glob("*.yaml"))


# Keys that change no trial's training (they word the report, or add tests after it): a study
# directory may be resumed under a file that sets them anew.
REPORT_KEYS = {"description", "thesis", "conclusion", "claims", "choose", "also_test"}


def same_trials(spec: dict, other: dict) -> bool:
    """Whether two study files define the same trials (they may differ in how the report words them)."""
    return {k: v for k, v in spec.items() if k not in REPORT_KEYS} == {
        k: v for k, v in other.items() if k not in REPORT_KEYS
    }


def save_spec(study: Study, out: Path) -> None:
    from subgoal.experiments.files import atomic_write_text

    atomic_write_text(out / "study.yaml", yaml.safe_dump(study.spec, sort_keys=False))
