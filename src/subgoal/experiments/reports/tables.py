"""Aggregate finished runs into a markdown table: per algorithm and world, the mean
over seeds of the final-test metrics with a 95% percentile-bootstrap interval."""

from __future__ import annotations

import re
from collections import defaultdict
from pathlib import Path

import numpy as np

from subgoal.errors import UsageError
from subgoal.experiments.files import read_json, read_metric_rows

_TOLERANCE = 1e-9  # success rates are fractions k/50 and their means: compare them as exact numbers


def bootstrap_ci(values, rng: np.random.Generator, n_boot: int = 10_000, level: float = 0.95):
    """(mean, low, high) of the mean of ``values`` by the percentile bootstrap."""
    values = np.asarray(values, dtype=float)
    values = values[~np.isnan(values)]
    if len(values) == 0:
        return float("nan"), float("nan"), float("nan")
    mean = float(values.mean())
    if len(values) == 1:
        return mean, mean, mean
    boot = values[rng.integers(len(values), size=(n_boot, len(values)))].mean(axis=1)
    lo, hi = np.percentile(boot, [50 * (1 - level), 50 * (1 + level)])
    return mean, float(lo), float(hi)


def _cell(values, rng, digits: int = 3) -> str:
    """A mean with its 95% interval; with 2-4 seeds the honest statement instead, the range."""
    mean, lo, hi = bootstrap_ci(values, rng)
    if np.isnan(mean):
        return "–"
    if lo == hi:
        return f"{mean:.{digits}f}"
    finite = np.asarray(values, dtype=float)
    finite = finite[~np.isnan(finite)]
    if len(finite) < 5:
        return f"{mean:.{digits}f} ({len(finite)} seeds: {finite.min():.{digits}f}–{finite.max():.{digits}f})"
    return f"{mean:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def sample_efficiency(
    run: Path,
    reach: float = 0.9,
    stay: float = 0.95,
    window: int = 10,
    until: int | None = None,
    unit: str = "episode",
) -> tuple[float, float]:
    """Where an evaluation first reaches ``reach``, and the first point from which the mean of the
    last ``window`` evaluations (500 episodes, the original's "sr") stays at or above ``stay`` until
    the end (or episode ``until``); NaN when never. Both in ``unit``: a column of metrics.csv,
    training episodes, environment steps (``env_steps``) or training seconds (``wall_seconds``)."""
    return sample_efficiencies(run, (unit,), reach, stay, window, until)[0]


def sample_efficiencies(
    run: Path,
    units: tuple[str, ...],
    reach: float = 0.9,
    stay: float = 0.95,
    window: int = 10,
    until: int | None = None,
) -> list[tuple[float, float]]:
    """``sample_efficiency`` in each of ``units``, from one read of the run's metrics.csv."""
    path = Path(run) / "metrics.csv"
    if not path.is_file():
        return [(float("nan"), float("nan"))] * len(units)
    rows = [r for r in read_metric_rows(path) if until is None or int(r["episode"]) <= until]
    rates = np.array([float(r["success_rate"]) for r in rows])
    first = next((k for k, sr in enumerate(rates) if sr >= reach - _TOLERANCE), None)
    stays = None
    for k in reversed(range(len(rows))):
        if rates[max(0, k - window + 1) : k + 1].mean() < stay - _TOLERANCE:  # 9.5 of 10 is 0.95, not 0.9499…
            break
        stays = k

    def at(k: int | None, unit: str) -> float:
        return float("nan") if k is None else float(rows[k][unit])

    return [(at(first, unit), at(stays, unit)) for unit in units]


def collect(runs: list[Path], test_file: str = "test.json") -> dict[str, list[dict]]:
    """Finished runs grouped by condition: the run directory's name without its ``-s<seed>``."""
    groups: dict[str, list[dict]] = defaultdict(list)
    for run in runs:
        path = Path(run) / test_file
        if not path.is_file():
            continue
        result = read_json(path)
        result["_first_reach"], result["_stays"] = sample_efficiency(run, until=result["episodes_trained"])
        groups[re.sub(r"-s\d+$", "", Path(run).name)].append(result)
    return groups


def table(runs: list[Path], test_file: str = "test.json") -> str:
    groups = collect(runs, test_file)
    if not groups:
        raise UsageError(f"no finished runs ({test_file}) among the {len(runs)} given")
    rng = np.random.default_rng(0)
    lines = [
        "| condition | seeds | episodes | test success | steps / optimal | mean steps (successes) "
        "| optimal mean | subgoals | eval first >= 0.9 | 500-ep mean >= 0.95 from | wall s / 1000 ep |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for condition, results in sorted(groups.items()):
        episodes = sorted({r["episodes_trained"] for r in results})
        per_k = [1000 * r["wall_seconds"] / r["episodes_trained"] for r in results]
        lines.append(
            f"| {condition} | {len(results)} ({', '.join(str(r['seed']) for r in results)}) "
            f"| {', '.join(map(str, episodes))} | {_cell([r['success_rate'] for r in results], rng)} "
            f"| {_cell([r['steps_over_optimal'] for r in results], rng)} "
            f"| {_cell([r['mean_steps_success'] for r in results], rng, 2)} "
            f"| {np.mean([r['optimal_mean_steps'] for r in results]):.3f} "
            f"| {_cell([r.get('subgoals_per_episode', float('nan')) for r in results], rng, 2)} "
            f"| {_episodes([r['_first_reach'] for r in results])} | {_episodes([r['_stays'] for r in results])} "
            f"| {np.median(per_k):.1f} |"
        )
    return "\n".join(lines)


def _episodes(values) -> str:
    return ", ".join("never" if np.isnan(v) else str(int(v)) for v in values)
