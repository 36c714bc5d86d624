"""Where the published peers rows come from: every archived trial ran exactly the configuration its
study file defines today (the algorithm's defaults, sized to the world, the study's own keys), so
no option of a row was set by hand; a row that runs a chosen option has the record of a choice
made on validation draws in the archive's ``choices/`` (written by ``subgoal choose --out``). And
every study's archived trials: none moved by a default changed after it ran, but for the known list."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from subgoal.experiments.config import to_dict
from subgoal.experiments.reports.study_trials import load_study_dir
from subgoal.experiments.setup import load_run_config
from subgoal.experiments.studies.executors import agent_differences, trial_dir

PEERS = Path(__file__).resolve().parents[1] / "results" / "runs" / "studies" / "peers"
ARCHIVED = sorted(p.name for p in (PEERS / "trials").iterdir()) if (PEERS / "trials").is_dir() else []


def test_the_peers_archive_holds_trials():
    assert ARCHIVED, "no archived peers trial: the peers page would be empty"


@pytest.mark.parametrize("name", ARCHIVED)
def test_an_archived_peers_trial_ran_its_study_configuration(name):
    study = load_study_dir(PEERS)
    trial = next(t for t in study.trials if t.name == name)
    # as it loads: a key added after the run (one that changes nothing it did) has its default
    ran = load_run_config(trial_dir(PEERS, trial))
    assert to_dict(ran) == to_dict(trial.config())


@pytest.mark.parametrize("record", sorted((PEERS / "choices").glob("*.json")), ids=lambda p: p.stem)
def test_a_chosen_option_of_a_row_was_chosen_on_validation_draws(record):
    choice = json.loads(record.read_text())
    assert choice["chosen_on"] == "validation" and choice["candidates"]
    assert {Path(t["run"]).name for t in choice["test"]} <= set(ARCHIVED)


SWEPT = sorted(p.parent.name for p in (PEERS / "trials").glob("*/options.json"))


@pytest.mark.parametrize("name", SWEPT)
def test_an_archived_options_sweep_tried_exactly_the_study_s_candidates_on_both_streams(name):
    study = load_study_dir(PEERS)
    trial = next(t for t in study.trials if t.name == name)
    sweep = json.loads((PEERS / "trials" / name / "options.json").read_text())
    assert [c["options"] for c in sweep["candidates"]] == list(trial.choose)
    for c in sweep["candidates"]:
        assert c["validation"]["stream"] == "validation" and "stream" not in c["test"]
        assert c["validation"]["seed"] == c["test"]["seed"] == trial.seed


EXTRA_TESTS = sorted(f"{p.parent.name}/{p.name}" for p in (PEERS / "trials").glob("*/test-*=*.json"))


@pytest.mark.parametrize("path", EXTRA_TESTS)
def test_an_archived_extra_test_is_a_setting_of_the_study_s_also_test_on_the_trial_s_own_draws(path):
    from subgoal.experiments.config import dotted_to_nested
    from subgoal.experiments.studies.spec import extra_test_file

    name, file = path.split("/")
    study = load_study_dir(PEERS)
    trial = next(t for t in study.trials if t.name == name)
    setting = next(s for s in trial.also_test if extra_test_file(s) == file)
    extra = json.loads((PEERS / "trials" / path).read_text())
    own = json.loads((PEERS / "trials" / name / "test.json").read_text())
    assert extra["test_options"] == dotted_to_nested(setting)["agent"] and "stream" not in extra
    for key in ("seed", "test_seed", "test_episodes", "episodes_trained", "optimal_mean_steps"):
        assert extra[key] == own[key], key  # the same trained agent on the same test draws


STUDIES = PEERS.parent
KNOWN_DIFFERENCES = Path(__file__).parent / "data" / "archived-differences.txt"


def test_no_default_changes_under_an_archived_trial_unseen():
    """Every archived trial of every study ran its study's configuration as resolved today but for
    the differences listed in tests/data/archived-differences.txt: older default changes, which the
    study reports name. A new default that moves an archived trial fails here until the studies that
    ran the old value set it (``set``, ``algo_set``, ``env_set``)."""
    found = []
    for study_dir in sorted(p for p in STUDIES.iterdir() if (p / "study.yaml").is_file()):
        study = load_study_dir(study_dir)
        for trial in study.trials:
            path = trial_dir(study_dir, trial)
            if (path / "config.yaml").is_file():
                found += [f"{study_dir.name} {path.name} {d}" for d in agent_differences(path, trial.config())]
    known = KNOWN_DIFFERENCES.read_text().splitlines()
    assert sorted(found) == known, {"new": sorted(set(found) - set(known)), "gone": sorted(set(known) - set(found))}
