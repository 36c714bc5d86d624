"""A study's archived trials as the reports read them: its definition, its finished trials by
condition, the rows of options chosen on validation draws, and a condition's grid point."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

from subgoal.errors import UsageError
from subgoal.experiments.config import load_yaml
from subgoal.experiments.files import read_json
from subgoal.experiments.studies.executors import trial_dir
from subgoal.experiments.studies.spec import Study, parse_study


def load_study_dir(study_dir: Path) -> Study:
    path = Path(study_dir) / "study.yaml"
    if not path.is_file():
        raise UsageError(f"{str(study_dir)!r} is not a study directory (no study.yaml)")
    return parse_study(load_yaml(path), str(path))


def finished_trials(study_dir: Path, study: Study):
    """The finished trials' tests by condition, the failed trials with their last error line, the rest."""
    by_condition: dict[str, list] = defaultdict(list)
    failed, missing = [], []
    for trial in study.trials:
        folder = trial_dir(study_dir, trial)
        if (folder / "test.json").is_file():
            by_condition[trial.condition].append((trial, read_json(folder / "test.json")))
        elif (folder / "error.txt").is_file():
            failed.append((trial, (folder / "error.txt").read_text().strip().splitlines()[-1]))
        else:
            missing.append(trial)
    return by_condition, failed, missing


CHOSEN = " chosen: "  # between a condition and the options of its chosen row


def chosen_trials(study_dir: Path, by_condition) -> dict[str, list]:
    """For each condition whose every finished trial holds an options sweep (the study's ``choose``):
    its trials with the tests of the options chosen on their validation figures, keyed by the
    condition and the options that differ from those the trials ran with."""
    from subgoal.experiments.config import dotted_get
    from subgoal.experiments.studies.choose import SWEEP_FILE, choose_from_sweeps

    out = {}
    for condition, rows in by_condition.items():
        trials = [t for t, _ in rows]
        folders = [trial_dir(study_dir, t) for t in trials]
        if not trials[0].choose or not all((f / SWEEP_FILE).is_file() for f in folders):
            continue
        record = choose_from_sweeps(folders, [read_json(f / SWEEP_FILE) for f in folders])
        ran = trials[0].config()
        changed = {k: v for k, v in record["chosen"].items() if dotted_get(ran, k) != v}
        options = ", ".join(f"{k.removeprefix('agent.')}={v}" for k, v in changed.items()) or "as trained"
        tests = [{k: v for k, v in test.items() if k != "run"} for test in record["test"]]
        out[f"{condition}{CHOSEN}{options}"] = list(zip(trials, tests))
    return out


def grid_point(study: Study, condition: str) -> str:
    """A condition's name without its algorithm and world: the grid point."""
    trial = next(t for t in study.trials if t.condition == condition)
    return condition.removeprefix(f"{trial.algo}-{Path(trial.env).stem}-")
