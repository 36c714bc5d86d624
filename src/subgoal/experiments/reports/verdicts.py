"""The thesis's claims judged on a study's finished trials (``subgoal report --claims``), and the
statement of the rule that judges them (``subgoal.experiments.studies.claims``)."""

from __future__ import annotations

from collections import Counter, defaultdict
from pathlib import Path

import numpy as np

from subgoal.experiments.files import read_json
from subgoal.experiments.reports.plots import read_metrics
from subgoal.experiments.reports.study_trials import finished_trials, grid_point, load_study_dir
from subgoal.experiments.studies.claims import LEVEL, METRICS, VERDICTS, verdict
from subgoal.experiments.studies.executors import trial_dir
from subgoal.experiments.studies.spec import Study


def study_verdicts(study_dir: Path, study: Study | None = None, by_condition=None, runs=None) -> list:
    """Each claim of the study judged on its finished trials (None where too few have finished);
    ``runs`` the trials' metrics by name where the caller has read them already."""
    study_dir = Path(study_dir)
    study = study or load_study_dir(study_dir)
    if by_condition is None:
        by_condition = finished_trials(study_dir, study)[0]
    if runs is None:
        runs = {t.name: read_metrics(trial_dir(study_dir, t)) for rows in by_condition.values() for t, _ in rows}
    out = []
    for claim in study.claims:
        read = METRICS[claim.metric][1]
        values = {
            c: [read(runs[t.name], test, claim.until) for t, test in by_condition.get(c, [])]
            for c in (claim.a, claim.b)
        }
        out.append((claim, verdict(claim, values)))
    return out


def verdict_cells(claim, result) -> list[str]:
    """ours (a, b, a - b [interval], the margin and seeds) and the verdict, as table cells."""
    if result is None:
        return ["waiting for two finished trials of each condition", "–"]
    margin = f"; margin ±{result.margin:g}" if result.margin is not None else ""
    seeds = f"{len(result.a_values)} v {len(result.b_values)} seeds"
    return [
        f"{claim.describe()}: {np.mean(result.a_values):.3f} vs {np.mean(result.b_values):.3f}, "
        f"a − b = {result.difference:+.3f} [{result.low:+.3f}, {result.high:+.3f}]{margin}; {seeds}",
        f"**{result.verdict}**",
    ]


def rule_statement() -> str:
    """How every verdict is decided, for the reports."""
    return (
        f"Verdicts (`subgoal.experiments.studies.claims`): Welch's t over seeds, each one-sided test at level "
        f"{LEVEL:g}; the interval is the matching {1 - 2 * LEVEL:.0%} Welch interval of a − b. `greater`/`less` "
        "holds when it lies on the claimed side of zero and does not hold when it lies on the other; `equal` "
        "(two one-sided tests) holds when it lies inside ± the metric's margin (measured noise: "
        "`benchmarks/claim_noise.py`) and does not hold when it lies beyond it; otherwise **not resolved**."
    )


def claims_section(study_dir: Path, study: Study, by_condition, runs) -> list[str]:
    """The report's claims table: each claim with its verdict (nothing for a study without claims)."""
    if not study.claims:
        return []
    lines = [
        "",
        "The study's claims, one by one. " + rule_statement(),
        "",
        "| claim | a | b | ours | verdict |",
        "|---|---|---|---|---|",
    ]
    for claim, result in study_verdicts(study_dir, study, by_condition, runs):
        short = [grid_point(study, c) for c in (claim.a, claim.b)]
        lines.append(f"| {claim.says} | {short[0]} | {short[1]} | " + " | ".join(verdict_cells(claim, result)) + " |")
    return lines


def claims_summary(study_dirs: list[Path]) -> str:
    """Every claim of the given studies in one table: the thesis's words, ours, the verdict; then the
    count of each verdict and the claims that rest on the same runs (not independent evidence)."""
    lines = [rule_statement(), "", "| study | claim | a | b | ours | verdict |", "|---|---|---|---|---|---|"]
    counts: Counter = Counter()
    sharing: dict[tuple[str, ...], list[str]] = defaultdict(list)
    for study_dir in study_dirs:
        study = load_study_dir(study_dir)
        by_condition = finished_trials(study_dir, study)[0]
        for claim, result in study_verdicts(study_dir, study, by_condition):
            points = " | ".join(grid_point(study, c) for c in (claim.a, claim.b))
            lines.append(
                f"| {study.name} | {claim.says} | {points} | " + " | ".join(verdict_cells(claim, result)) + " |"
            )
            counts[result.verdict if result is not None else "waiting"] += 1
            for condition in (claim.a, claim.b):
                runs = _runs_of(study_dir, study.name, [t for t, _ in by_condition.get(condition, [])])
                sharing[runs].append(f"{study.name}: {claim.says}")
    total = sum(counts.values())
    lines += [
        "",
        f"Of {total} claims: " + ", ".join(f"{counts[v]} {v}" for v in (*VERDICTS, "waiting") if counts[v]) + ".",
    ]
    shared = {key: says for key, says in sharing.items() if len(says) > 1}
    if shared:
        lines += [
            "",
            "Claims that rest on the same runs (one set of trials, adopted ones by their source, serves each):",
        ]
        lines += [
            f"- {len(says)} claims on {_shorten(runs)}: " + "; ".join(says)
            for runs, says in sorted(shared.items(), key=lambda item: -len(item[1]))
        ]
    return "\n".join(lines) + "\n"


def _runs_of(study_dir: Path, study_name: str, finished: list) -> tuple[str, ...]:
    """The runs behind a condition's finished trials: an adopted trial's source, else the trial itself."""
    sources = []
    for trial in finished:
        adopted = trial_dir(study_dir, trial) / "adopted.json"
        if adopted.is_file():  # a trial of another study, or a run of its own
            source = Path(read_json(adopted)["source"])
            sources.append(
                f"{source.parent.parent.name}/{source.name}" if source.parent.name == "trials" else source.name
            )
        else:
            sources.append(f"{study_name}/{trial.name}")
    return tuple(sorted(sources))


def _shorten(runs: tuple[str, ...]) -> str:
    """A set of runs named by their common name and seeds, where they share one."""
    stems = {r.rsplit("-s", 1)[0] for r in runs}
    if len(stems) == 1:
        return f"{stems.pop()} (seeds {', '.join(r.rsplit('-s', 1)[1] for r in runs)})"
    return ", ".join(runs)
