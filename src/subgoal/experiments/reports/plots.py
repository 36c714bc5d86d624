"""Learning curves: success (and the other evaluation curves) against episodes, environment steps
and wall-clock, runs of one algorithm and world, or of one study condition, pooled as a mean with a
95% bootstrap band."""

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


# The curves a study figure shows where its runs record them (flat learners have no low level;
# only RCVL has a vicinity; runs from before diagnostics.csv have no vicinity curve).
PANEL_CURVES = (
    ("success_rate", "evaluation success (50 episodes)"),
    ("low_success", "low-level success"),
    ("subgoals_per_episode", "subgoals per episode"),
    ("vicinity_mean_size", "mean vicinity size (poses)"),
)


DETAILED_WORLDS = 2  # a study with more worlds gets one panel a world: success against interaction
COMPACT_COLUMNS = 4


def panel_figure(groups: dict[str, dict[str, list[dict]]], out: Path) -> Path:
    """``groups[world][condition]`` = the runs' metrics. Up to ``DETAILED_WORLDS`` worlds: one row
    of panels per world and x axis (training episodes, environment steps), one panel per curve any
    run records; more worlds: one panel a world, evaluation success against environment steps, so
    the figure stays readable (and small) however many worlds a study spans."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = [m for by_condition in groups.values() for members in by_condition.values() for m in members]
    worlds = sorted(groups)
    if len(worlds) <= DETAILED_WORLDS:
        shown = [(k, label) for k, label in PANEL_CURVES if any(np.isfinite(m.get(k, [np.nan])).any() for m in runs)]
        panels = [(env, x, y) for env in worlds for x in X_AXES[:2] for y in shown]
        columns = len(shown)
    else:
        panels = [(env, X_AXES[1], PANEL_CURVES[0]) for env in worlds]
        columns = min(COMPACT_COLUMNS, len(worlds))
    rng = np.random.default_rng(0)

    # One colour a condition without its world, so an algorithm keeps its colour in every panel.
    def hue(env: str, condition: str) -> str:
        return condition.replace(f"-{Path(env).stem}", "", 1)

    hues = sorted({hue(env, c) for env, by_condition in groups.items() for c in by_condition})
    palette = plt.get_cmap("tab10" if len(hues) <= 10 else "tab20")
    colour_of = {h: palette(i % palette.N) for i, h in enumerate(hues)}
    n_rows = -(-len(panels) // columns)
    fig, axes = plt.subplots(n_rows, columns, figsize=(4.6 * columns, 3.4 * n_rows), squeeze=False)
    for ax, (env, (x_key, x_label), (y_key, y_label)) in zip(axes.flat, panels):
        for condition, members in sorted(groups[env].items()):
            curves = [m for m in members if np.isfinite(m.get(y_key, [np.nan])).any()]
            if not curves:
                continue
            grid = np.linspace(max(c[x_key][0] for c in curves), min(c[x_key][-1] for c in curves), 200)
            mean, lo, hi = bootstrap_band(np.stack([np.interp(grid, c[x_key], c[y_key]) for c in curves]), rng)
            colour = colour_of[hue(env, condition)]
            ax.plot(grid, mean, color=colour, label=f"{hue(env, condition)} (n={len(curves)})")
            ax.fill_between(grid, lo, hi, color=colour, alpha=0.2, linewidth=0)
        ax.set_title(Path(env).stem, fontsize=9)
        ax.set_xlabel(x_label)
        ax.ticklabel_format(axis="x", style="sci", scilimits=(0, 4))
        ax.set_ylabel(y_label)
        ax.grid(alpha=0.3)
        if y_key == PANEL_CURVES[0][0]:
            ax.legend(fontsize=6, loc="lower right")
    for ax in axes.flat[len(panels) :]:
        ax.set_visible(False)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return out
