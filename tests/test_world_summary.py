"""`subgoal report STUDY --by-world`: a study's worlds by algorithm, and whether a rival matches or beats
the reference there, judged by the claim rule."""

from __future__ import annotations

import json

import pytest
import yaml

from subgoal.cli import main
from subgoal.errors import UsageError
from subgoal.experiments.reports.world_summary import rival_verdict, world_summary
from subgoal.experiments.studies.spec import parse_study

SPEC = {
    "name": "glance",
    "algos": ["rcvl", "sorb", "ddqn-her", "hierq@three-levels"],
    "envs": ["Empty-5x5", "FourRooms-5x5"],
    "seeds": 3,
    "episodes": 50,
}


def _study(tmp_path, success: dict[tuple[str, str], list[float]]):
    """A study directory whose trials of (algorithm as the study file names it, world) tested as given."""
    (tmp_path / "study.yaml").write_text(yaml.safe_dump(SPEC))
    for trial in parse_study(SPEC).trials:
        algo = trial.algo if trial.preset == "default" else f"{trial.algo}@{trial.preset}"
        values = success.get((algo, trial.env), [])
        if trial.seed < len(values):
            folder = tmp_path / "trials" / trial.name
            folder.mkdir(parents=True)
            test = {"success_rate": values[trial.seed], "steps_over_optimal": 1.1}
            (folder / "test.json").write_text(json.dumps(test))
    return tmp_path


def test_a_verdict_says_ahead_behind_or_matched_only_where_the_seeds_show_it():
    assert rival_verdict([1.0, 1.0, 0.99], [0.30, 0.28, 0.31]) == "ahead"
    assert rival_verdict([0.30, 0.28, 0.31], [1.0, 1.0, 0.99]) == "behind"
    assert rival_verdict([1.0, 1.0, 1.0], [1.0, 0.999, 1.0]) == "matched"
    assert rival_verdict([1.0, 1.0, 1.0], [0.99, 0.95, 0.998]) == "not resolved"  # 0.979 but spread wide
    assert rival_verdict([1.0, 1.0, 1.0], [0.5]) == "too few seeds"


def test_the_table_has_a_row_a_world_and_says_when_a_rival_matches_or_beats_the_reference(tmp_path):
    study = _study(
        tmp_path,
        {
            ("rcvl", "Empty-5x5"): [1.0, 1.0, 1.0],
            ("sorb", "Empty-5x5"): [1.0, 1.0, 0.999],
            ("ddqn-her", "Empty-5x5"): [0.5, 0.45, 0.52],
            ("rcvl", "FourRooms-5x5"): [0.60, 0.62, 0.58],
            ("hierq@three-levels", "FourRooms-5x5"): [0.90, 0.92, 0.91],
        },
    )
    lines = [line for line in world_summary(study).splitlines() if line.startswith("| ")]
    rows = {line.split(" | ")[0].strip("| "): line for line in lines}
    assert rows["world"].startswith("| world | rcvl | sorb | ddqn-her | hierq preset=three-levels |")
    assert "**sorb matches it**" in rows["Empty-5x5"] and "ahead of ddqn-her" in rows["Empty-5x5"]
    assert "| 0.490 (3) |" in rows["Empty-5x5"] and "1.000, 1.10x (3)" in rows["Empty-5x5"]
    assert "**hierq preset=three-levels beats it**" in rows["FourRooms-5x5"]
    assert rows["FourRooms-5x5"].split(" | ").count("–") == 2  # sorb and ddqn-her did not finish there


def test_the_command_prints_it_and_refuses_an_algorithm_the_study_lacks(tmp_path, capsys):
    study = _study(tmp_path, {("rcvl", "Empty-5x5"): [1.0, 1.0, 1.0], ("sorb", "Empty-5x5"): [0.2, 0.3, 0.25]})
    assert main(["report", str(study), "--by-world", "rcvl"]) == 0
    assert "no: rcvl ahead of every rival" in capsys.readouterr().out
    with pytest.raises(UsageError, match="no algorithm 'ppo'"):
        world_summary(study, "ppo")
    assert main(["report", str(study), "--by-world", "ppo"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "no algorithm 'ppo'" in err
