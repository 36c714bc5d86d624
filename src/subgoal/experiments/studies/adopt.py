"""A longer finished run serves as a study trial: its first N episodes are an N-episode run.

Training never reads its horizon (``protocol.episodes``), evaluations draw from their
own streams, and a test at episode N (``protocol.test_at``) draws exactly as the final
test of an N-episode run (tested), so a 50k-episode run tested at 25k is the 25k trial
of the same configuration and seed. Adopting copies its config (with the trial's
horizon), its metrics and diagnostics up to N, that test and the source's tests at the trial's own
earlier test points, and records where they came from in ``adopted.json``; nothing is trained.
"""

from __future__ import annotations

import csv
import io
import os
import shutil
from dataclasses import replace
from pathlib import Path

from subgoal.errors import UsageError
from subgoal.experiments.config import save_yaml, to_dict
from subgoal.experiments.files import atomic_write_json, atomic_write_text, read_json, read_metric_rows
from subgoal.experiments.setup import load_run_config
from subgoal.experiments.studies.spec import Trial


def _comparable(cfg) -> dict:
    """A configuration without the keys that do not change what the first N episodes do: the
    horizon, the test points and when checkpoints were written."""
    protocol = replace(cfg.protocol, episodes=0, test_at=[], checkpoint_every=0, checkpoint_seconds=0)
    return to_dict(replace(cfg, protocol=protocol))


def matching_trial(source: Path, trials: list[Trial]) -> tuple[Trial, Path]:
    """The trial ``source`` can stand for, and the source's test file at the trial's horizon."""
    cfg = load_run_config(source)
    for trial in trials:
        want = trial.config()
        if _comparable(want) != _comparable(cfg):
            continue
        n = want.protocol.episodes
        test = source / ("test.json" if n == cfg.protocol.episodes else f"test-ep{n}.json")
        if not test.is_file():
            raise UsageError(f"{source} matches trial {trial.name} but holds no test at episode {n} ({test.name})")
        _interim_tests(source, trial)
        return trial, test
    raise UsageError(f"{source} matches no trial of the study (configuration, seed, or horizon differ)")


def _interim_tests(source: Path, trial: Trial) -> list[Path]:
    """The source's tests at the trial's test points before its horizon; refused if one is missing."""
    protocol = trial.config().protocol
    tests = [source / f"test-ep{k}.json" for k in sorted(set(protocol.test_at)) if k < protocol.episodes]
    for test in tests:
        if not test.is_file():
            raise UsageError(f"{source} holds no {test.name}, a test point of trial {trial.name}")
    return tests


def _rows_to(path: Path, n: int) -> str:
    """The CSV at ``path`` up to episode ``n``, as text; refused if it stops before ``n`` or is not
    a run's metrics or diagnostics file."""
    rows = [row for row in read_metric_rows(path, ("episode",)) if int(row["episode"]) <= n]
    if not rows or int(rows[-1]["episode"]) != n:
        raise UsageError(f"{path} does not reach episode {n}")
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return text.getvalue()


def adopt_run(source: Path, trial: Trial, test: Path, dest: Path) -> None:
    """Write ``dest`` as the finished trial, from ``source``'s first episodes and ``test``:
    its metrics and, where the source wrote them, its diagnostics (the vicinity's size)."""
    if dest.exists() and any(dest.iterdir()):
        raise UsageError(f"{dest} already holds the trial {trial.name}; remove it to adopt {source}")
    cfg = trial.config()
    n = cfg.protocol.episodes
    tables = {
        name: _rows_to(source / name, n) for name in ("metrics.csv", "diagnostics.csv") if (source / name).is_file()
    }
    if "metrics.csv" not in tables:
        raise UsageError(f"{source} holds no metrics.csv")
    result = read_json(test)
    interim = {path.name: read_json(path) for path in _interim_tests(source, trial)}
    # Written beside the trial and renamed into place whole: a killed adoption leaves no half trial.
    staging = dest.parent / f".{dest.name}.adopting"
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir(parents=True)
    save_yaml(cfg, staging / "config.yaml")
    for name, text in tables.items():
        atomic_write_text(staging / name, text)
    atomic_write_json(staging / "adopted.json", {"source": str(source), "source_test": test.name, "episodes": n})
    for name, interim_result in interim.items():
        atomic_write_json(staging / name, interim_result)
    atomic_write_json(staging / "test.json", result)
    if dest.exists():
        dest.rmdir()  # empty, checked above
    os.rename(staging, dest)
