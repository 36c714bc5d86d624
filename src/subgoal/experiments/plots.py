"""Learning curves: success against episodes, environment steps and wall-clock,
runs of one algorithm and world pooled as a mean with a 95% bootstrap band."""

from __future__ import annotations

import warnings
from collections import defaultdict
from pathlib import Path

import numpy as np

from subgoal.errors import UsageError
from subgoal.experiments.files import read_metric_rows

X_AXES = (("episode", "training episodes"), ("env_steps", "environment steps"), ("wall_seconds", "wall-clock (s)"))


def read_metrics(run: Path) -> dict[str, np.ndarray]:
    """A run's evaluations, column by column, with its diagnostics.csv columns (RCVL's vicinity size, ...)
    where it has one: NaN at an evaluation it has no row for (a run resumed from before the file existed)."""
    path = Path(run) / "metrics.csv"
    if not path.is_file():
        raise UsageError(f"{str(run)!r} has no metrics.csv")
    rows = read_metric_rows(path)
    if not rows:
        raise UsageError(f"{str(run)!r} has no evaluations yet")
    columns = {k: np.array([_number(r[k]) for r in rows]) for k in rows[0]}
    extra = Path(run) / "diagnostics.csv"
    if extra.is_file():
        by_episode = {int(r["episode"]): r for r in read_metric_rows(extra, numeric=("episode",))}
        names = next(iter(by_episode.values())).keys() - {"episode"} if by_episode else ()
        for name in sorted(names):
            columns[name] = np.array([_number(by_episode.get(int(e), {}).get(name, "")) for e in columns["episode"]])
    return columns


def _number(text: str) -> float:
    return float(text) if text != "" else np.nan


def run_label(run: Path) -> str:
    from subgoal.experiments.setup import load_run_config

    cfg = load_run_config(run)
    return f"{cfg.algo} / {Path(cfg.env).stem}"


def bootstrap_band(curves: np.ndarray, rng: np.random.Generator, n_boot: int = 2000, level: float = 0.95):
    """Mean over runs (axis 0) and a percentile-bootstrap interval of that mean."""
    with warnings.catch_warnings():  # an evaluation where no run has a value (no low run yet) stays NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        mean = np.nanmean(curves, axis=0)
        if len(curves) < 2:
            return mean, mean, mean
        picks = rng.integers(len(curves), size=(n_boot, len(curves)))
        boot = np.nanmean(curves[picks], axis=1)
        lo, hi = np.nanpercentile(boot, [50 * (1 - level), 50 * (1 + level)], axis=0)
    return mean, lo, hi


def plot_runs(runs: list[Path], out: Path, labels: list[str] | None = None, metric: str = "success_rate") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups: dict[str, list[dict]] = defaultdict(list)
    for run in runs:
        groups[run_label(run)].append(read_metrics(run))
    if labels and len(labels) != len(groups):
        raise UsageError(f"{len(labels)} labels for {len(groups)} groups of runs")
    rng = np.random.default_rng(0)
    fig, axes = plt.subplots(1, len(X_AXES), figsize=(5 * len(X_AXES), 3.6), sharey=True)
    for g, (name, members) in enumerate(groups.items()):
        label = labels[g] if labels else f"{name} (n={len(members)})"
        for ax, (xkey, xlabel) in zip(axes, X_AXES):
            top = min(m[xkey][-1] for m in members)
            grid = np.linspace(0, top, 200)
            curves = np.stack([np.interp(grid, m[xkey], m[metric]) for m in members])
            mean, lo, hi = bootstrap_band(curves, rng)
            (line,) = ax.plot(grid, mean, label=label)
            ax.fill_between(grid, lo, hi, color=line.get_color(), alpha=0.2, linewidth=0)
            ax.set_xlabel(xlabel)
    axes[0].set_ylabel(metric.replace("_", " "))
    axes[0].legend(loc="lower right", fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    plt.close(fig)
