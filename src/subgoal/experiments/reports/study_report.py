"""``subgoal report STUDY_DIR``: a study's per-trial results aggregated over seeds.

Point estimates and 95% stratified-bootstrap intervals (rliable) of the mean and
the interquartile mean (IQM) of the final-test metrics, the probability of
improvement between conditions, the thesis's figures beside ours, and learning
curves with bootstrap bands. Everything is computed from the trials' files.
"""

from __future__ import annotations

import math
from collections import defaultdict
from pathlib import Path

import numpy as np

from subgoal.experiments.files import archive_name, read_json
from subgoal.experiments.reports.intervals import BOOTSTRAP_REPS, improvement_probabilities, interval_estimates
from subgoal.experiments.reports.plots import panel_figure, read_metrics
from subgoal.experiments.reports.study_trials import CHOSEN, chosen_trials, finished_trials, load_study_dir
from subgoal.experiments.reports.tables import sample_efficiencies
from subgoal.experiments.reports.verdicts import claims_section
from subgoal.experiments.studies.claims import METRICS
from subgoal.experiments.studies.executors import agent_differences, trial_dir
from subgoal.experiments.studies.spec import Study
from subgoal.worlds.point_maze import is_point_maze

MIN_SEEDS_FOR_INTERVAL = 5  # with fewer, a bootstrap interval of the mean is about the min-max range


def _fmt(est: dict | None, key: str = "mean", digits: int = 3, values=None) -> str:
    """A mean with its 95% interval; with fewer than 5 seeds the honest statement, the range."""
    if est is None or math.isnan(est[key]):
        return "–"
    if values is not None and len(values) < MIN_SEEDS_FOR_INTERVAL:
        if key != "mean" or len(values) == 1:  # one seed: its figure, as report._cell gives it
            return f"{est[key]:.{digits}f}"
        return f"{est[key]:.{digits}f} ({len(values)} seeds: {min(values):.{digits}f}–{max(values):.{digits}f})"
    lo, hi = est[f"{key}_ci"]
    return f"{est[key]:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def study_report(study_dir: Path) -> str:
    """The markdown report of a study; also writes its figures into ``STUDY_DIR/figures``."""
    study_dir = Path(study_dir)
    study = load_study_dir(study_dir)
    by_condition, failed, missing = finished_trials(study_dir, study)
    chosen = chosen_trials(study_dir, by_condition)
    results = [r for rows in by_condition.values() for _, r in rows]
    runs = {t.name: read_metrics(trial_dir(study_dir, t)) for rows in by_condition.values() for t, _ in rows}
    adopted = {
        t.name: read_json(trial_dir(study_dir, t) / "adopted.json")
        for rows in by_condition.values()
        for t, _ in rows
        if (trial_dir(study_dir, t) / "adopted.json").is_file()
    }
    differing = _configuration_differences(study_dir, by_condition)
    lines = _header(study_dir, study, results)
    rows = {**by_condition, **chosen}  # a chosen row: the condition's trials, tested with the options chosen
    lines += _condition_table(study_dir, study, rows, runs, adopted, differing)
    lines += _chosen_note(chosen)
    lines += _differences_note(differing)
    lines += _planner_table(rows)
    lines += _also_tested_table(study_dir, by_condition)
    lines += _comparisons_by_world(rows, runs)
    lines += claims_section(study_dir, study, by_condition, runs)
    lines += _figure(study_dir, by_condition, runs)
    lines += _adopted_note(adopted)
    if failed:
        lines += ["", "Failed trials:"] + [f"- {t.name}: {err}" for t, err in failed]
    if missing and len(missing) > MISSING_LISTED:
        lines += [
            "",
            f"Not finished: {len(missing)} of {len(study.trials)} trials (`subgoal study --status` lists them).",
        ]
    elif missing:
        lines += ["", f"Not finished: {', '.join(t.name for t in missing)}"]
    return "\n".join(lines) + "\n"


def _chosen_note(chosen) -> list[str]:
    if not chosen:
        return []
    return [
        "",
        f"A row '…{CHOSEN.rstrip()} OPTIONS' is its condition's trials tested with the test-time options chosen on "
        "validation draws (tasks that leave out the test's): each trial validated and tested every combination "
        "of the study's `choose` options after training (its options.json); the combination with the best mean "
        "validation success over the seeds was chosen (ties: the shorter paths, then the first listed), reading "
        "no test; OPTIONS names those that differ from the trials' own.",
    ]


def _header(study_dir: Path, study: Study, results: list[dict]) -> list[str]:
    where = "" if study_dir.name == study.name else f" (in `{study_dir.name}`)"
    lines = [f"## Study `{study.name}`{where}", ""]
    if study.description:
        lines += [study.description, ""]
    if study.spec.get("conclusion"):
        lines += [f'The thesis concludes: "{study.spec["conclusion"]}"', ""]
    wall = sum(r["wall_seconds"] for r in results)
    episodes = sorted({r["episodes_trained"] for r in results})
    return lines + [
        f"{len(results)} of {len(study.trials)} trials finished; episodes per trial {', '.join(map(str, episodes))}; "
        f"{wall / 60:.0f} min of training in all; {_machines(results)}. Each figure: mean over seeds "
        f"[95% stratified-bootstrap interval, rliable, {BOOTSTRAP_REPS} resamples] with 5 seeds or more; with "
        "fewer, the mean and the range of the seeds (such an interval would be about that range); IQM the "
        f"interquartile mean; the test is {results[0]['test_episodes'] if results else '–'} greedy episodes per "
        "trial. Sample efficiency, median over seeds, in training episodes and in environment steps (which "
        "include preliminary acquisition's): where a 50-episode evaluation first reaches 0.9, and the first "
        "point from which the mean of the last 10 evaluations (500 episodes) stays ≥ 0.95; the first also in "
        "seconds of training (wall-clock, while other runs shared the cores: an upper bound). Wall-clock per 1000 "
        "training episodes, median over seeds; peak RSS, the largest of the seeds' training processes.",
        "",
    ]


_TEST_METRICS = {
    "success": lambda r: r["success_rate"],
    "steps_over_optimal": lambda r: r["steps_over_optimal"],
    "mean_steps": lambda r: r["mean_steps_success"],
}


def _condition_table(study_dir: Path, study: Study, by_condition, runs, adopted, differing) -> list[str]:
    """One row a condition: the test with its interval, sample efficiency, cost, the thesis's figure."""
    est = {
        name: interval_estimates(
            {c: [f(r) for _, r in rows] for c, rows in by_condition.items()}, min_runs=MIN_SEEDS_FOR_INTERVAL
        )
        for name, f in _TEST_METRICS.items()
    }
    thesis = study.thesis or {}
    final_vicinity = {
        t.name: METRICS["vicinity_size"][1](runs[t.name], r, None) for rows in by_condition.values() for t, r in rows
    }
    vicinity = any(np.isfinite(v) for v in final_vicinity.values())
    lines = [
        "| condition | seeds | test success | success IQM | steps / optimal | mean steps (successes) | optimal "
        "| subgoals | eval ≥ 0.9 at | ≥ 0.95 from | eval ≥ 0.9 at (env steps) | ≥ 0.95 from (env steps) "
        "| eval ≥ 0.9 at (wall s) | wall s / 1000 ep | peak RSS MB |"
        + (" final vicinity |" if vicinity else "")
        + " thesis |",
        "|---" * (17 if vicinity else 16) + "|",
    ]
    if any(is_point_maze(t.env) for rows in by_condition.values() for t, _ in rows):
        lines[:0] = [
            "On a continuous world (PointMaze) no optimum is known: its steps / optimal and optimal "
            "columns are the steps over, and the mean of, a lower bound on any episode's steps "
            "(docs/continuous.md).",
            "",
        ]
    for condition in sorted(by_condition):
        rows = by_condition[condition]
        rs = [r for _, r in rows]
        subgoals = [r.get("subgoals_per_episode", float("nan")) for r in rs]
        per_k = np.median([1000 * r["wall_seconds"] / r["episodes_trained"] for r in rs])
        rss = [r["peak_rss_mb"] for r in rs if "peak_rss_mb" in r]  # older tests lack it
        units = ("episode", "env_steps", "wall_seconds")
        # (trial, unit, reach / stay) -> per unit, the seeds' reach and stay
        found = np.array([sample_efficiencies(trial_dir(study_dir, t), units) for t, _ in rows]).transpose(1, 2, 0)
        (reach, stay), (reach_steps, stay_steps), (reach_wall, _) = found
        values = {name: [f(r) for r in rs] for name, f in _TEST_METRICS.items()}
        lines.append(
            f"| {condition}{' *' if any(c == condition for c, _ in differing) else ''}"
            f"{' †' if any(t.name in adopted for t, _ in rows) else ''} "
            f"| {len(rs)} ({', '.join(str(t.seed) for t, _ in rows)}) "
            f"| {_fmt(est['success'].get(condition), values=values['success'])} "
            f"| {_fmt(est['success'].get(condition), 'iqm', values=values['success'])} "
            f"| {_fmt(est['steps_over_optimal'].get(condition), values=values['steps_over_optimal'])} "
            f"| {_fmt(est['mean_steps'].get(condition), digits=2, values=values['mean_steps'])} "
            f"| {np.mean([r['optimal_mean_steps'] for r in rs]):.3f} "
            f"| {'–' if np.isnan(subgoals).all() else f'{np.nanmean(subgoals):.2f}'} "
            f"| {_median_episode(reach)} | {_median_episode(stay)} "
            f"| {_median_episode(reach_steps)} | {_median_episode(stay_steps)} | {_median_episode(reach_wall)} "
            f"| {per_k:.1f} "
            f"| {f'{max(rss):,.0f}' if rss else '–'} "
            + (f"| {_mean_of_finite([final_vicinity[t.name] for t, _ in rows])} " if vicinity else "")
            + f"| {thesis.get(condition, '–')} |"
        )
    return lines


MISSING_LISTED = 12  # unfinished trials named one by one; more are counted

PLANNER_FIGURES = {
    "graph_nodes": ("graph nodes", "{:,.0f}"),
    "graph_edges": ("graph edges", "{:,.0f}"),
    "planning_wall_seconds_per_episode": ("planning s / episode", "{:.4f}"),
    "replans_per_episode": ("replans / episode", "{:.2f}"),
}


def _planner_table(by_condition) -> list[str]:
    """The graph planners' own figures of their final tests (SoRB), mean over seeds."""
    planned = {c: [r for _, r in rows] for c, rows in by_condition.items() if all("graph_nodes" in r for _, r in rows)}
    if not planned:
        return []
    lines = [
        "",
        "The graph planners' final tests, mean over seeds:",
        "",
        "| condition | " + " | ".join(label for label, _ in PLANNER_FIGURES.values()) + " |",
        "|---" * (len(PLANNER_FIGURES) + 1) + "|",
    ]
    for condition in sorted(planned):
        cells = [form.format(np.mean([r[k] for r in planned[condition]])) for k, (_, form) in PLANNER_FIGURES.items()]
        lines.append(f"| {condition} | " + " | ".join(cells) + " |")
    return lines


def _differences_note(differing) -> list[str]:
    if not differing:
        return []
    lines = [
        "",
        "\\* Ran another configuration than the study file resolves to today (the trial's config.yaml against "
        "today's defaults and size rule, as `key: ran -> today`); the row reports what ran:",
    ]
    return lines + [
        f"- {condition}, seed{'s' if len(seeds) > 1 else ''} {', '.join(map(str, seeds))}: {', '.join(diffs)}"
        for (condition, diffs), seeds in differing.items()
    ]


ALSO_TESTED_FIGURES = {
    "success_rate": ("test success", "{:.3f}"),
    "steps_over_optimal": ("steps / optimal", "{:.3f}"),
    "low_success": ("low-level success", "{:.3f}"),
    "subgoals_per_episode": ("subgoals", "{:.2f}"),
}


def _also_tested_table(study_dir: Path, by_condition) -> list[str]:
    """The tests with other test-time settings (the study's ``also_test``) beside each trial's own,
    over the finished trials that have both: a bound or a probe, never a row of the tables above."""
    from subgoal.experiments.studies.spec import extra_test_file

    lines = []
    for condition in sorted(by_condition):
        rows = by_condition[condition]
        for setting in rows[0][0].also_test:
            name = extra_test_file(setting)
            pairs = [
                (test, read_json(trial_dir(study_dir, t) / name))
                for t, test in rows
                if (trial_dir(study_dir, t) / name).is_file()
            ]
            if not pairs:
                continue
            cells = []
            for key, (_, form) in ALSO_TESTED_FIGURES.items():
                own, other = (np.nanmean([pair[i].get(key, np.nan) for pair in pairs]) for i in (0, 1))
                cells.append(f"{form.format(own)} → {form.format(other)}" if np.isfinite(own) else "–")
            setting_text = ", ".join(f"{k.removeprefix('agent.')}={v}" for k, v in setting.items())
            seeds = ", ".join(str(test["seed"]) for test, _ in pairs)
            cells = [setting_text, f"{len(pairs)} of {len(rows)} ({seeds})", *cells]
            lines.append(f"| {condition} | " + " | ".join(cells) + " |")
    if not lines:
        return []
    return [
        "",
        "Each trial also tested after training with the test-time settings of the study's `also_test`, on its "
        "own test draws (`test-SETTING.json` beside its test.json): its own test → the other, mean over the "
        "finished trials that have both. Never chosen, never a row of the tables above.",
        "",
        "| condition | setting | seeds | " + " | ".join(label for label, _ in ALSO_TESTED_FIGURES.values()) + " |",
        "|---" * (len(ALSO_TESTED_FIGURES) + 3) + "|",
        *lines,
    ]


def _comparisons_by_world(by_condition, runs) -> list[str]:
    """Per world with two conditions or more: success at equal interaction and P(row > column)."""
    lines: list[str] = []
    by_world: dict[str, list[str]] = defaultdict(list)
    for condition, rows in by_condition.items():
        by_world[rows[0][0].env].append(condition)
    for world, names in sorted(by_world.items()):
        if len(names) < 2:
            continue
        names = sorted(names)
        trained = [n for n in names if CHOSEN not in n]  # a chosen row's evaluations are its condition's
        if len(trained) > 1:
            lines += _equal_interaction(runs, by_condition, world, trained)
        probs = improvement_probabilities({c: [r["success_rate"] for _, r in by_condition[c]] for c in names})
        seeds = min(len(by_condition[c]) for c in names)
        caveat = (
            ""
            if seeds >= MIN_SEEDS_FOR_INTERVAL
            else f" (with {seeds} {'seed' if seeds == 1 else 'seeds'} a condition, each probability compares a handful "
            "of runs: a tendency, not a certainty)"
        )
        lines += [
            "",
            f"{world}: probability that the row's test success exceeds the column's (rliable), 95% interval{caveat}:",
        ]
        lines += ["", "| P(row > column) | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
        for x in names:
            cells = ["–" if x == y else "{:.2f} [{:.2f}, {:.2f}]".format(*probs[(x, y)]) for y in names]
            lines.append(f"| {x} | " + " | ".join(cells) + " |")
    return lines


def _figure(study_dir: Path, by_condition, runs) -> list[str]:
    if not by_condition:
        return []
    groups: dict[str, dict[str, list]] = defaultdict(lambda: defaultdict(list))
    for condition, rows in sorted(by_condition.items()):
        for t, _ in rows:
            groups[t.env][condition].append(runs[t.name])
    figure = panel_figure(groups, study_dir / "figures" / "learning-curves.png")
    return ["", f"![learning curves]({figure.relative_to(study_dir)})"] if figure else []


def _adopted_note(adopted) -> list[str]:
    if not adopted:
        return []
    lines = [
        "",
        "† Adopted trials (`subgoal study --adopt`: a finished run of the trial's configuration and seed, as long "
        "or longer: its first episodes and its test there). Their wall-clock and peak RSS are the source run's, "
        "of the code and machine it ran on (the source study's ANNOTATIONS.md), so on a row marked † those "
        "columns do not compare speed with the other rows:",
    ]
    return lines + [
        f"- {name}: {archive_name(a['source'])} ({a['source_test']})" for name, a in sorted(adopted.items())
    ]


def _configuration_differences(study_dir: Path, by_condition: dict) -> dict[tuple[str, tuple], list[int]]:
    """The seeds of each condition's finished trials that ran agent settings other than today's
    resolution of the study, grouped by (condition, their differences)."""
    groups: dict[tuple[str, tuple], list[int]] = defaultdict(list)
    for condition, rows in sorted(by_condition.items()):
        for trial, _ in rows:
            diffs = agent_differences(trial_dir(study_dir, trial), trial.config())
            if diffs:
                groups[(condition, tuple(diffs))].append(trial.seed)
    return dict(groups)


def _mean_of_finite(values: list[float]) -> str:
    finite = [v for v in values if np.isfinite(v)]
    if not finite:
        return "–"
    return f"{np.mean(finite):.1f}" + ("" if len(finite) == len(values) else f" ({len(finite)} of {len(values)})")


def _machines(results: list[dict]) -> str:
    """Where the trials were tested, as their test.json files name it (older ones do not)."""
    named = sorted({r["machine"] for r in results if "machine" in r})
    unnamed = sum("machine" not in r for r in results)
    parts = [f"{sum(r.get('machine') == m for r in results)} on {m}" for m in named]
    if unnamed:
        parts.append(f"{unnamed} on a machine their test.json does not name")
    return "trials tested " + "; ".join(parts) if parts else "no trial finished"


def _equal_interaction(runs: dict, by_condition, world: str, names: list[str]) -> list[str]:
    """Conditions that spend different interaction per episode (preliminary acquisition, say)
    compared at the same environment steps: where the leanest trial of the world ends."""
    curves = {c: [runs[t.name] for t, _ in by_condition[c]] for c in names}
    budget = min(c["env_steps"][-1] for runs in curves.values() for c in runs)
    lines = [
        "",
        f"{world} at equal interaction: the mean evaluation success of the last 10 evaluations (500 episodes) "
        f"before {budget:,.0f} environment steps, where the leanest trial ends; mean over seeds (range):",
        "",
        "| condition | evaluation success | training episodes by then (median) |",
        "|---|---|---|",
    ]
    for c in names:
        means, episodes = [], []
        for run in curves[c]:
            within = run["env_steps"] <= budget
            means.append(float(np.mean(run["success_rate"][within][-10:])) if within.any() else float("nan"))
            episodes.append(run["episode"][within][-1] if within.any() else 0)
        lines.append(f"| {c} | {np.mean(means):.3f} ({min(means):.3f}–{max(means):.3f}) | {np.median(episodes):,.0f} |")
    return lines


def _median_episode(episodes: np.ndarray) -> str:
    """Median over seeds of an episode count; a seed that never got there counts as later than all."""
    reached = episodes[~np.isnan(episodes)]
    if len(reached) * 2 <= len(episodes):
        return f"– ({len(reached)} of {len(episodes)})"
    median = np.sort(np.where(np.isnan(episodes), np.inf, episodes))[(len(episodes) - 1) // 2]  # lower median
    return f"{median:,.0f}" + ("" if len(reached) == len(episodes) else f" ({len(reached)} of {len(episodes)})")
