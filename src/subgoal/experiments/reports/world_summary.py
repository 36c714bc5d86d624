"""A study at a glance: one row a world, one column an algorithm, and whether any rival of a
reference algorithm matches or beats it there.

Each cell is the mean final test success over the finished seeds, with steps over the optimum where
the runs succeed; the last column judges, world by world, the reference against each rival on test
success with the claim rule of ``studies/claims.py`` (Welch's one-sided tests at level 0.05, and for
"matches" the equivalence test with the measured margin), so that a row reads "ahead" only where the
seeds resolve it and "matches" only where equivalence is shown.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np

from subgoal.errors import UsageError
from subgoal.experiments.reports.study_trials import chosen_trials, finished_trials, grid_point, load_study_dir
from subgoal.experiments.studies.claims import LEVEL, MARGINS, Claim, difference_interval, judge

METRIC = "test_success"


def _column(study, trial) -> str:
    """An algorithm as the study names it: its name, and its grid point or preset if it has one."""
    point = grid_point(study, trial.condition)
    return trial.algo if point == trial.condition else f"{trial.algo} {point}"


def _cell(tests: list[dict]) -> str:
    success = np.mean([t["success_rate"] for t in tests])
    excess = [t.get("steps_over_optimal", np.nan) for t in tests]
    excess = [e for e in excess if e is not None and np.isfinite(e)]
    shown = f"{success:.3f}"
    if success >= 0.5 and excess:
        shown += f", {np.mean(excess):.2f}x"
    return f"{shown} ({len(tests)})"


def rival_verdict(reference: list[float], rival: list[float]) -> str:
    """How the reference stands against one rival on a world's test success: ``ahead``, ``matched``,
    ``behind`` or ``not resolved`` (fewer than two seeds a side: ``too few seeds``)."""
    if len(reference) < 2 or len(rival) < 2:
        return "too few seeds"
    _, low, high = difference_interval(reference, rival)
    for expect, verdict in (("greater", "ahead"), ("less", "behind"), ("equal", "matched")):
        if judge(Claim("", METRIC, "reference", "rival", expect), low, high) == "holds":
            return verdict
    return "not resolved"


def _verdicts(reference: str, rivals: dict[str, list[float]], own: list[float]) -> str:
    if not own:
        return f"{reference} not finished"
    found = {name: rival_verdict(own, values) for name, values in rivals.items() if values}
    if not found:
        return "no rival finished"
    if all(v == "ahead" for v in found.values()):
        return f"no: {reference} ahead of every rival"
    parts = []
    for label, verdict in (("beats it", "behind"), ("matches it", "matched")):
        names = [n for n, v in found.items() if v == verdict]
        if names:
            parts.append(f"**{', '.join(names)} {label}**")
    for label, verdict in (("not resolved against", "not resolved"), ("too few seeds against", "too few seeds")):
        names = [n for n, v in found.items() if v == verdict]
        if names:
            parts.append(f"{label} {', '.join(names)}")
    ahead = [n for n, v in found.items() if v == "ahead"]
    if ahead:
        parts.append(f"ahead of {', '.join(ahead)}")
    return "; ".join(parts)


def world_summary(study_dir: Path, reference: str = "rcvl") -> str:
    """The markdown table of a study's finished trials by world and algorithm (see the module)."""
    study = load_study_dir(Path(study_dir))
    by_condition, _, _ = finished_trials(Path(study_dir), study)
    columns: list[str] = []
    for trial in study.trials:
        if _column(study, trial) not in columns:
            columns.append(_column(study, trial))
    if reference not in columns:
        raise UsageError(f"study {study.name!r} has no algorithm {reference!r}; it has {', '.join(columns)}")
    columns.remove(reference)
    columns.insert(0, reference)
    worlds = list(dict.fromkeys(t.env for t in study.trials))
    tests: dict[tuple[str, str], list[dict]] = defaultdict(list)
    for rows in by_condition.values():
        for trial, test in rows:
            tests[(trial.env, _column(study, trial))].append(test)

    def chosen_column(trial) -> str:
        return f"{_column(study, trial)} (options chosen)"

    sweeping = [rows[0][0] for rows in by_condition.values() if rows[0][0].choose]
    for trial in sweeping:  # a column for each algorithm whose trials sweep options
        if chosen_column(trial) not in columns:
            columns.insert(columns.index(_column(study, trial)) + 1, chosen_column(trial))
    swept = set()
    for rows in chosen_trials(Path(study_dir), by_condition).values():
        swept.add(rows[0][0].condition)
        for trial, test in rows:
            tests[(trial.env, chosen_column(trial))].append(test)
    # finished trials that sweep options, without every sweep: adopted from another study
    unswept = {(t.env, chosen_column(t)) for t in sweeping if t.condition not in swept}
    lines = [
        f"| world | {' | '.join(columns)} | does a rival match or beat {reference}? |",
        "|---" * (len(columns) + 2) + "|",
    ]
    for world in worlds:
        cells = [
            _cell(tests[(world, c)]) if tests[(world, c)] else "not swept" if (world, c) in unswept else "–"
            for c in columns
        ]
        success = {c: [t["success_rate"] for t in tests[(world, c)]] for c in columns}
        verdict = _verdicts(reference, {c: success[c] for c in columns[1:]}, success[reference])
        lines.append(f"| {world} | {' | '.join(cells)} | {verdict} |")
    lines += [
        "",
        "Each cell: mean test success over the finished seeds (their number in brackets) and, where it is 0.5 or "
        "more, the mean steps over the optimum (on a continuous world, over its lower bound); – not finished. "
        + (
            "'(options chosen)': the same trials tested with the test-time options chosen on validation draws (the "
            "study's table names them); not swept: some finished trial holds no options sweep (one adopted from "
            "another study, whose checkpoint is gone, or one whose sweep is still to be made). "
            if any(c.endswith(" (options chosen)") for c in columns)
            else ""
        )
        + "The "
        f"last column judges {reference} against each rival on test success: ahead (behind) where Welch's "
        f"one-sided test at level {LEVEL} shows it higher (lower), matched where the equivalence test within "
        f"±{MARGINS[METRIC]} (the noise measured between trainings of one configuration in FourRooms) holds, otherwise "
        "not resolved.",
    ]
    return "\n".join(lines) + "\n"
