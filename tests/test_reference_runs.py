"""A short run of every algorithm gives the metrics recorded before the last refactor.

The recordings (``tests/data/reference/<machine>``, made by ``python tests/reference_runs.py``) are
compared column by column, string for string, wall-clock left out. Each holds the kind of machine
it was made on: on a CPU of another kind torch's matrix kernels round differently, so a machine
with no recording of its own says so and skips rather than compare trajectories that may rightly
part.
"""

from __future__ import annotations

import json
import math

import pytest
from reference_runs import RECORDINGS, RUNS, machine, recording_dir, run

DATA = recording_dir(machine())
RECORDED_ON = sorted(path.read_text().strip() for path in RECORDINGS.glob("*/MACHINE"))


def _same(a, b) -> bool:
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))


@pytest.mark.parametrize("name", list(RUNS))
def test_a_short_run_is_the_recorded_one(tmp_path, name):
    if not (DATA / "MACHINE").is_file() or (DATA / "MACHINE").read_text().strip() != machine():
        pytest.skip(f"recorded on {RECORDED_ON}, this is {machine()}: rerun tests/reference_runs.py before a change")
    if not (DATA / f"{name}.csv").is_file():
        pytest.skip(f"{name} has no recording on {machine()}: python tests/reference_runs.py records it")
    rows, test = run(name, tmp_path)
    recorded = (DATA / f"{name}.csv").read_text().splitlines()
    assert rows[0] == recorded[0], "metrics.csv columns changed"
    for mine, theirs in zip(rows[1:], recorded[1:], strict=True):
        assert mine == theirs, f"{name}: evaluation row differs\n now {mine}\n was {theirs}"
    was = json.loads((DATA / f"{name}.test.json").read_text())
    assert test.keys() == was.keys()
    assert all(_same(test[k], was[k]) for k in was), {k: (test[k], was[k]) for k in was if not _same(test[k], was[k])}
