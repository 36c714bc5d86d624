"""Options chosen on validation draws inside a study: every trial sweeps the candidates after it
trains (while its checkpoint exists), and the choice is made later from the archived sweeps alone,
by the same rule as ``subgoal choose`` on the checkpoints."""

from __future__ import annotations

import json
import shutil

import yaml
from helpers import outcome

from subgoal.cli import main
from subgoal.experiments.files import read_json
from subgoal.experiments.reports.world_summary import world_summary
from subgoal.experiments.studies.choose import SWEEP_FILE, choose

CANDIDATES = {"agent.retry_stuck": [False, True], "agent.test_budget_factor": [1, 2]}
STUDY = {
    "name": "chosen",
    "algos": ["lrgp", "ddqn-her"],
    "envs": ["Empty-5x5"],
    "seeds": 2,
    "episodes": 60,
    "set": {
        "protocol.eval_every": 30,
        "protocol.eval_episodes": 10,
        "protocol.test_episodes": 40,
        "protocol.checkpoint_every": 30,
    },
    "choose": {"lrgp": CANDIDATES},
}


def _write(tmp_path, spec, name="study.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(spec))
    return path


def test_a_study_sweeps_its_trials_and_reports_the_option_chosen_on_validation(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["study", str(_write(tmp_path, STUDY)), "--out", str(out), "--workers", "2"]) == 0
    runs = [out / "trials" / f"lrgp-Empty-5x5-s{seed}" for seed in (0, 1)]
    sweeps = [read_json(run / SWEEP_FILE) for run in runs]
    assert not (out / "trials" / "ddqn-her-Empty-5x5-s0" / SWEEP_FILE).exists()  # only the algorithms named
    for sweep in sweeps:
        assert sweep["validation_episodes"] == 40 and len(sweep["candidates"]) == 4
        for c in sweep["candidates"]:
            assert c["validation"]["stream"] == "validation" and "stream" not in c["test"]
    # the choice from the sweeps is the choice `subgoal choose` makes on the checkpoints
    record = choose(runs, [c["options"] for c in sweeps[0]["candidates"]], 40)
    best = next(i for i, c in enumerate(sweeps[0]["candidates"]) if c["options"] == record["chosen"])
    for sweep, test in zip(sweeps, record["test"]):
        assert outcome(sweep["candidates"][best]["test"]) == outcome({k: v for k, v in test.items() if k != "run"})
    report = (out / "report.md").read_text()
    trained = {"agent.retry_stuck": False, "agent.test_budget_factor": 2}  # LRGP's defaults in Empty-5x5
    changed = {k: v for k, v in record["chosen"].items() if v != trained[k]}
    options = ", ".join(f"{k.removeprefix('agent.')}={v}" for k, v in changed.items()) or "as trained"
    assert f"| lrgp-Empty-5x5 chosen: {options} " in report
    equal = report.split("at equal interaction")[1].split("\n\n")[1]  # its table: a chosen row trained nothing
    assert "chosen" not in equal and equal.count("\n| ") == 2  # below its header: the two trained conditions
    header, _, row = world_summary(out, reference="lrgp").splitlines()[:3]
    assert header.startswith("| world | lrgp | lrgp (options chosen) | ddqn-her |")
    chosen_success = sum(t["success_rate"] for t in record["test"]) / 2
    assert row.split(" | ")[2].startswith(f"{chosen_success:.3f}")


def test_a_missing_sweep_is_made_on_the_next_study_run_while_its_checkpoint_exists(tmp_path, capsys):
    spec = {**STUDY, "algos": ["lrgp"], "seeds": 1}
    out = tmp_path / "out"
    path = _write(tmp_path, spec)
    assert main(["study", str(path), "--out", str(out)]) == 0
    run = out / "trials" / "lrgp-Empty-5x5-s0"
    first = read_json(run / SWEEP_FILE)
    (run / SWEEP_FILE).unlink()
    capsys.readouterr()
    assert main(["study", str(path), "--out", str(out), "--status"]) == 0
    assert "tests after training (options sweep, also_test) are due" in capsys.readouterr().out
    assert main(["study", str(path), "--out", str(out)]) == 0
    assert "tested" in capsys.readouterr().out
    again = read_json(run / SWEEP_FILE)
    assert [[outcome(c["validation"]), outcome(c["test"])] for c in again["candidates"]] == [
        [outcome(c["validation"]), outcome(c["test"])] for c in first["candidates"]
    ]
    (run / SWEEP_FILE).unlink()
    shutil.rmtree(run / "checkpoints")  # as an archived trial: its sweep can no longer be made
    assert main(["study", str(path), "--out", str(out), "--status"]) == 0
    assert "its checkpoint is gone" in capsys.readouterr().out
    header, _, row = world_summary(out, reference="lrgp").splitlines()[:3]
    assert header.startswith("| world | lrgp | lrgp (options chosen) |") and row.split(" | ")[2] == "not swept"
    assert main(["study", str(path), "--out", str(out)]) == 0
    assert "skipped" in capsys.readouterr().out and not (run / SWEEP_FILE).exists()


def test_a_sweep_may_be_added_to_a_finished_study_and_bad_candidates_are_refused(tmp_path, capsys):
    spec = {k: v for k, v in STUDY.items() if k != "choose"} | {"algos": ["lrgp"], "seeds": 1}
    out = tmp_path / "out"
    assert main(["study", str(_write(tmp_path, spec)), "--out", str(out)]) == 0
    swept = _write(tmp_path, {**spec, "choose": {"lrgp": CANDIDATES}}, "b.yaml")
    assert main(["study", str(swept), "--out", str(out)]) == 0
    assert (out / "trials" / "lrgp-Empty-5x5-s0" / SWEEP_FILE).is_file()
    for choose_key, message in (
        ({"lrgp": {"agent.low.lr": [0.1]}}, "choose.lrgp: only the test-time options of lrgp change a trained agent"),
        ({"sorb": CANDIDATES}, "choose.sorb: no such algorithm in the study"),
        ({"lrgp": {"agent.shortcut": ["sometimes"]}}, "shortcut must be one of"),
        ({"lrgp": {"agent.retry_stuck": []}}, "non-empty lists"),
    ):
        capsys.readouterr()
        assert main(["study", str(_write(tmp_path, {**spec, "choose": choose_key}, "c.yaml")), "--out", str(out)]) == 2
        err = capsys.readouterr().err.strip()
        assert message in err and "\n" not in err, err


def test_also_test_tests_a_trial_with_another_setting_after_training_as_subgoal_eval_does(tmp_path, capsys):
    spec = {k: v for k, v in STUDY.items() if k != "choose"} | {
        "algos": ["sorb", "ddqn-her"],
        "seeds": 1,
        "also_test": {"sorb": [{"agent.edges": "oracle"}, {"agent.waypoint_match": "cell"}]},
    }
    out = tmp_path / "out"
    path = _write(tmp_path, spec)
    assert main(["study", str(path), "--out", str(out)]) == 0
    run = out / "trials" / "sorb-Empty-5x5-s0"
    extra = read_json(run / "test-edges=oracle.json")
    assert extra["test_options"] == {"edges": "oracle"} and "stream" not in extra
    assert not list((out / "trials" / "ddqn-her-Empty-5x5-s0").glob("test-edges*"))  # only the algorithm named
    capsys.readouterr()
    assert main(["eval", str(run), "--set", "agent.edges=oracle", "--episodes", "40", "--json"]) == 0
    assert outcome(extra) == outcome(json.loads(capsys.readouterr().out))
    assert extra["graph_edges"] != read_json(run / "test.json")["graph_edges"]  # not the trial's own test
    by_cell = read_json(run / "test-waypoint_match=cell.json")  # the first setting does not carry over
    assert by_cell["test_options"] == {"waypoint_match": "cell"}
    assert by_cell["graph_edges"] == read_json(run / "test.json")["graph_edges"]
    report = (out / "report.md").read_text()
    assert "| sorb-Empty-5x5 | edges=oracle | 1 of 1 (0) |" in report
    (run / "test-edges=oracle.json").unlink()
    assert main(["study", str(path), "--out", str(out), "--status"]) == 0
    assert "tests after training (options sweep, also_test) are due" in capsys.readouterr().out
    assert main(["study", str(path), "--out", str(out)]) == 0
    assert outcome(read_json(run / "test-edges=oracle.json")) == outcome(extra)
    for also, message in (
        ({"sorb": {"agent.lr": 0.1}}, "also_test.sorb: only the test-time options of sorb change a trained agent"),
        ({"lrgp": {"agent.edges": "oracle"}}, "also_test.lrgp: no such algorithm in the study"),
        ({"sorb": {"agent.edges": "exact"}}, "edges"),
        ({"sorb": ["agent.edges=oracle"]}, "also_test.sorb must map"),
    ):
        capsys.readouterr()
        assert main(["study", str(_write(tmp_path, {**spec, "also_test": also}, "c.yaml")), "--out", str(out)]) == 2
        err = capsys.readouterr().err.strip()
        assert message in err and "\n" not in err, err
