"""Studies: expansion, both executors, resume, failure isolation, and the statistics."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
import yaml
from helpers import metrics_without_wall, outcome

from subgoal.cli import main
from subgoal.errors import UsageError
from subgoal.experiments.files import read_json
from subgoal.experiments.machine import machine
from subgoal.experiments.reports.intervals import improvement_probabilities, interval_estimates
from subgoal.experiments.reports.study_report import study_report
from subgoal.experiments.runs.rundir import RunLock
from subgoal.experiments.studies.claims import MARGINS, Claim, difference_interval, judge
from subgoal.experiments.studies.executors import run_trials, trial_dir
from subgoal.experiments.studies.progress import core_time
from subgoal.experiments.studies.spec import load_study, parse_study

TINY = {
    "name": "tiny",
    "algos": ["ddqn-her"],
    "envs": ["Empty-5x5"],
    "seeds": 2,
    "episodes": 50,
    "set": {
        "protocol.eval_every": 25,
        "protocol.eval_episodes": 10,
        "protocol.test_episodes": 20,
        "protocol.checkpoint_every": 25,
        "protocol.checkpoint_seconds": 0,
    },
    "grid": {"agent.q.lr": [0.0003, 0.001]},
}


CLAIM = {"says": "x", "metric": "test_success", "a": "q.lr=0.001", "b": "q.lr=0.0003", "expect": "greater"}


def write_study(tmp_path, spec, name="study.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(spec))
    return path


def test_expansion_names_every_trial():
    study = parse_study(TINY)
    assert [t.name for t in study.trials] == [
        "ddqn-her-Empty-5x5-q.lr=0.0003-s0",
        "ddqn-her-Empty-5x5-q.lr=0.0003-s1",
        "ddqn-her-Empty-5x5-q.lr=0.001-s0",
        "ddqn-her-Empty-5x5-q.lr=0.001-s1",
    ]
    assert study.trials[2].config().agent.q.lr == 0.001
    assert study.trials[0].condition == "ddqn-her-Empty-5x5-q.lr=0.0003"
    points = parse_study({**TINY, "grid": [{"agent.q.lr": 0.01}, {"agent.q.lr": 0.02, "agent.q.tau": 0.01}]})
    assert len(points.trials) == 4 and points.trials[2].config().agent.q.tau == 0.01


def test_an_algorithm_may_run_with_its_own_preset_beside_its_default():
    study = parse_study({**TINY, "algos": ["hierq", "hierq@three-levels"], "grid": [{"agent.alpha": 1.0}], "seeds": 1})
    assert [t.name for t in study.trials] == [
        "hierq-Empty-5x5-alpha=1.0-s0",
        "hierq-Empty-5x5-preset=three-levels-alpha=1.0-s0",
    ]
    assert [t.config().agent.levels for t in study.trials] == [2, 3]
    assert all(t.config().agent.alpha == 1.0 for t in study.trials)


def test_env_set_sets_keys_for_one_algorithm_in_one_world_only():
    study = parse_study(
        {
            **TINY,
            "algos": ["ddqn-her", "ddqn"],
            "envs": ["Empty-5x5", "FourRooms-5x5"],
            "grid": [{"agent.q.tau": 0.01}],
            "seeds": 1,
            "algo_set": {"ddqn-her": {"agent.q.lr": 0.002}},
            "env_set": {"Empty-5x5": {"ddqn-her": {"agent.q.lr": 0.005, "agent.q.tau": 0.5}}},
        }
    )
    settings = {(t.algo, t.env): (t.config().agent.q.lr, t.config().agent.q.tau) for t in study.trials}
    assert settings[("ddqn-her", "Empty-5x5")] == (0.005, 0.01)  # over algo_set; the grid point wins
    assert settings[("ddqn-her", "FourRooms-5x5")] == (0.002, 0.01)
    assert settings[("ddqn", "Empty-5x5")][0] == settings[("ddqn", "FourRooms-5x5")][0] != 0.005


def test_a_grid_point_may_have_more_seeds_than_the_others():
    study = parse_study({**TINY, "seeds_per_condition": {"q.lr=0.001": [0, 1, 3, 4]}})
    seeds = {}
    for t in study.trials:
        seeds.setdefault(t.condition, []).append(t.seed)
    assert seeds == {"ddqn-her-Empty-5x5-q.lr=0.0003": [0, 1], "ddqn-her-Empty-5x5-q.lr=0.001": [0, 1, 3, 4]}


def test_every_bundled_study_parses():
    from importlib.resources import files

    names = sorted(p.name.removesuffix(".yaml") for p in files("subgoal.studies").iterdir() if p.name.endswith(".yaml"))
    assert "main-comparison" in names and "preliminary-5k" in names
    for name in names:
        study = load_study(name)
        assert study.trials and study.name == name


@pytest.mark.parametrize(
    ("study", "reference", "changes"),
    [  # a candidate's study and the study of what it is judged against: (level, key) -> (ours, theirs)
        (
            "rcvl-defaults",
            "rcvl-improved",
            {("low", "lr"): (1e-3, 3e-4), ("high", "lr"): (1e-3, 3e-4), ("high", "updates_per_episode"): (2, 5)},
        ),
        ("high-updates", "learning-rate", {("high", "updates_per_episode"): (2, 5)}),
    ],
)
def test_a_candidates_study_differs_from_its_reference_only_in_the_candidate(study, reference, changes):
    from subgoal.experiments.config import to_dict

    def agents(name):
        return {t.name: to_dict(t.config().agent) for t in load_study(name).trials}

    ours, theirs = agents(study), agents(reference)
    assert ours.keys() == theirs.keys()
    for name, agent in ours.items():
        for (level, key), (value, reference_value) in changes.items():
            assert (agent[level][key], theirs[name][level][key]) == (value, reference_value), name
            agent[level][key] = reference_value
        assert agent == theirs[name], name


THESIS_STUDIES = {  # thesis chapter 5's development studies and searches: (section, trials)
    # trials: three seeds a condition, five for those of the fifth-seed list
    "symmetry": ("§5.2.1", 10),
    "low-learning-phase": ("§5.2.2", 15),
    "flat-vs-round": ("§5.2.3", 10),
    "radius": ("§5.3.1", 21),
    "preliminary-samples": ("§5.3.2", 19),
    "repetitions": ("§5.3.3", 18),
    "low-horizon": ("§5.3.4", 18),
    "high-horizon": ("§5.3.5", 16),
}


@pytest.mark.parametrize("name", THESIS_STUDIES)
def test_the_thesis_studies_run_the_thesis_preset_and_quote_its_conclusion(name):
    study = load_study(name)
    section, trials = THESIS_STUDIES[name]
    assert len(study.trials) == trials and {t.preset for t in study.trials} == {"thesis"}
    assert {t.episodes for t in study.trials} == {25_000} and {t.env for t in study.trials} == {"FourRooms-15x15"}
    assert section in study.spec["conclusion"] and section in study.description
    assert study.claims  # the conclusion as checks the report judges


@pytest.mark.parametrize(
    "change,message",
    [
        ({"colour": "red"}, "unknown study key 'colour'"),
        ({"algos": ["ppo"]}, "unknown algorithm 'ppo'"),
        ({"algos": ["ddqn-her@levelled"]}, "ddqn-her has no preset 'levelled'"),
        ({"seeds_per_condition": {"q.lr=9": 5}}, "'q.lr=9', which is no grid point"),
        ({"envs": ["Mars-9x9"]}, "unknown world"),
        ({"algos": []}, "empty grid"),
        ({"grid": {"agent.q.lr": []}}, "non-empty lists"),
        ({"set": {"agent.q.nope": 1}}, "unknown config key 'agent.q.nope'"),
        ({"algo_set": {"rcvl": {"agent.radius": 2}}}, "algo_set.rcvl: no such algorithm in the study"),
        ({"algo_set": {"ddqn-her": 3}}, "algo_set must map algorithms to mappings of config keys"),
        ({"algo_set": {"ddqn-her": {"agent.q.nope": 1}}}, "unknown config key 'agent.q.nope'"),
        ({"env_set": {"Mars-9x9": {"ddqn-her": {}}}}, "env_set.Mars-9x9: no such world in the study"),
        ({"env_set": {"Empty-5x5": {"rcvl": {}}}}, "env_set.Empty-5x5.rcvl: no such algorithm"),
        ({"env_set": {"Empty-5x5": {"ddqn-her": [1]}}}, "env_set.Empty-5x5 must map algorithms"),
        ({"env_set": {"Empty-5x5": {"ddqn-her": {"agent.q.nope": 1}}}}, "unknown config key 'agent.q.nope'"),
        ({"thesis": {"ddqn-her-Empty-5x5-lr=1": "x"}}, "'ddqn-her-Empty-5x5-lr=1' is none of them"),
        ({"claims": [{**CLAIM, "a": "q.lr=0.5"}]}, "'q.lr=0.5' names no condition"),
        ({"claims": [{**CLAIM, "metric": "fun"}]}, "unknown metric 'fun'"),
        ({"claims": [{**CLAIM, "expect": "bigger"}]}, "expect must be one of greater, less, equal"),
        ({"claims": [{k: v for k, v in CLAIM.items() if k != "b"}]}, "missing key 'b'"),
    ],
)
def test_bad_study_files_are_refused_before_anything_runs(tmp_path, capsys, change, message):
    path = write_study(tmp_path, {**TINY, **change})
    assert main(["study", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err
    assert not (tmp_path / "out").exists()


def test_tiny_study_same_results_on_local_and_ray_backends(tmp_path):
    pytest.importorskip("ray")
    study = parse_study(TINY)
    local, ray_dir = tmp_path / "local", tmp_path / "ray"
    run_trials(study.trials, local, backend="local", workers=2)
    run_trials(study.trials, ray_dir, backend="ray", workers=2)
    for trial in study.trials:
        a, b = trial_dir(local, trial), trial_dir(ray_dir, trial)
        assert metrics_without_wall(a) == metrics_without_wall(b)
        ta, tb = (json.loads((d / "test.json").read_text()) for d in (a, b))
        assert outcome(ta) == outcome(tb)


def test_resume_skips_finished_trials_and_isolates_a_failure(tmp_path):
    maze = tmp_path / "maze.txt"
    maze.write_text(".....\n.....\n.....\n")
    spec = {**TINY, "envs": ["Empty-5x5", str(maze)], "seeds": 1, "grid": {"agent.q.lr": [0.0003]}}
    study = parse_study(spec)
    out = tmp_path / "study"
    first = run_trials(study.trials[:1], out, workers=1)
    assert [r["status"] for r in first] == ["finished"]
    maze.unlink()  # valid when the study was checked, gone when its trial runs: that trial fails
    half = trial_dir(out, study.trials[0])
    records = {r["name"]: r for r in run_trials(study.trials, out, workers=2)}
    assert records[study.trials[0].name]["status"] == "skipped"
    failed = records[study.trials[1].name]
    assert failed["status"] == "failed" and "maze.txt" in failed["error"]
    assert (trial_dir(out, study.trials[1]) / "error.txt").is_file()
    # an interrupted trial (a checkpoint, no test) is resumed, not restarted
    (half / "test.json").unlink()
    shutil.rmtree(half / "checkpoints")
    again = {r["name"]: r for r in run_trials(study.trials[:1], out, workers=1)}
    assert again[study.trials[0].name]["status"] == "resumed"


def test_study_command_writes_the_report(tmp_path, capsys):
    path = write_study(
        tmp_path,
        {
            **TINY,
            "seeds": 2,
            "grid": {"agent.q.lr": [0.0003, 0.001]},
            "thesis": {"ddqn-her-Empty-5x5-q.lr=0.001": "a thesis figure"},
            "conclusion": "a thesis conclusion",
            "claims": [
                {"says": "the rate does not matter", "metric": "test_success", "a": "q.lr=0.001", "b": "q.lr=0.0003"}
                | {"expect": "equal"}
            ],
        },
    )
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--workers", "2"]) == 0
    report = (out / "report.md").read_text()
    success = {
        lr: [
            read_json(out / "trials" / f"ddqn-her-Empty-5x5-q.lr={lr}-s{s}" / "test.json")["success_rate"]
            for s in (0, 1)
        ]
        for lr in ("0.001", "0.0003")
    }
    diff, low, high = difference_interval(success["0.001"], success["0.0003"])
    row = next(line for line in report.splitlines() if line.startswith("| the rate does not matter |"))
    assert f"{np.mean(success['0.001']):.3f} vs {np.mean(success['0.0003']):.3f}" in row
    assert f"a − b = {diff:+.3f} [{low:+.3f}, {high:+.3f}]; margin ±{MARGINS['test_success']:g}; 2 v 2 seeds" in row
    verdict = judge(Claim("x", "test_success", "a", "b", "equal"), low, high)
    assert row.endswith(f"| **{verdict}** |")
    capsys.readouterr()
    assert main(["report", "--claims", str(out)]) == 0
    assert f"| tiny | {row[2:]}" in capsys.readouterr().out
    assert "ddqn-her-Empty-5x5-q.lr=0.001" in report and "a thesis figure" in report
    assert 'The thesis concludes: "a thesis conclusion"' in report
    assert f"trials tested 4 on {machine()}." in report  # the trials' machine, as their test.json names it
    rss = max(
        read_json(out / "trials" / f"ddqn-her-Empty-5x5-q.lr=0.001-s{s}" / "test.json")["peak_rss_mb"] for s in (0, 1)
    )
    assert 50 < rss < 4096 and f"| {rss:,.0f} |" in report  # the largest of the condition's trials
    assert "P(row > column)" in report and (out / "figures" / "learning-curves.png").is_file()
    assert main(["report", str(out), "--out", str(tmp_path / "results.md")]) == 0
    assert (tmp_path / "results.md").read_text() == study_report(out)
    # the report's wording may change under a finished study; its trials may not
    spec = yaml.safe_load(path.read_text())
    reworded = write_study(tmp_path, {**spec, "conclusion": "worded anew", "claims": []}, "reworded.yaml")
    capsys.readouterr()
    assert main(["study", str(reworded), "--out", str(out)]) == 0
    assert capsys.readouterr().out.count("skipped") == 4 and "worded anew" in (out / "report.md").read_text()
    regridded = write_study(tmp_path, {**spec, "seeds": 3}, "regridded.yaml")
    assert main(["study", str(regridded), "--out", str(out)]) == 2
    assert "holds another study" in capsys.readouterr().err
    # a third seed planned and not yet trained: two claims rest on the two finished runs alone
    twice = {**spec, "seeds_per_condition": {"q.lr=0.001": 3}, "claims": spec["claims"] * 2}
    (out / "study.yaml").write_text(yaml.safe_dump(twice))
    capsys.readouterr()
    assert main(["report", "--claims", str(out)]) == 0
    assert "- 2 claims on tiny/ddqn-her-Empty-5x5-q.lr=0.001 (seeds 0, 1): " in capsys.readouterr().out


def test_interval_estimates_on_fixed_data():
    est = interval_estimates({"a": np.array([0.0, 0.5, 0.6, 1.0]), "b": np.array([0.3, 0.3, 0.3])})
    assert est["a"]["mean"] == pytest.approx(0.525)
    assert est["a"]["iqm"] == pytest.approx(0.55)  # the middle two of four runs
    lo, hi = est["a"]["mean_ci"]
    assert 0.0 <= lo < 0.525 < hi <= 1.0
    assert est["b"]["mean"] == pytest.approx(0.3) and est["b"]["mean_ci"] == pytest.approx((0.3, 0.3))


def test_an_interval_is_its_own_groups_and_small_groups_get_points_only():
    five = np.array([0.1, 0.4, 0.45, 0.9, 0.95])
    alone = interval_estimates({"c": five})["c"]
    beside = interval_estimates({"a": np.array([0.0, 0.5, 0.6, 1.0]), "c": five}, min_runs=5)
    assert beside["c"] == alone  # resampled on its own, whatever comes before it
    three = {"x": np.array([0.9, 0.95, 1.0]), "y": np.array([0.8, 0.97, 0.99])}
    pair = improvement_probabilities(three)[("x", "y")]
    assert improvement_probabilities({"w": five, **three})[("x", "y")] == pair
    assert beside["a"]["mean"] == pytest.approx(0.525) and beside["a"]["mean_ci"] == (beside["a"]["mean"],) * 2
    assert beside["a"]["iqm"] == pytest.approx(0.55) and beside["a"]["iqm_ci"] == (beside["a"]["iqm"],) * 2


def test_intervals_are_reproducible_and_leave_the_global_generator_alone():
    # rliable resamples with numpy's global generator: two reports of the same data must still agree
    scores = {"a": np.array([0.1, 0.4, 0.45, 0.9, 0.95]), "b": np.array([0.2, 0.8, 0.5])}
    np.random.seed(123)
    expected_next = np.random.random()
    np.random.seed(123)
    first = interval_estimates(scores)
    np.random.seed(7)  # a different global state must not change the intervals
    second = interval_estimates(scores)
    assert first["a"]["mean_ci"] == second["a"]["mean_ci"] and first["b"]["iqm_ci"] == second["b"]["iqm_ci"]
    np.random.seed(123)
    improvement_probabilities(scores)
    assert np.random.random() == expected_next


def test_our_probability_of_improvement_is_rliables_number():
    from rliable import metrics

    from subgoal.experiments.reports.intervals import probability_of_improvement

    rng = np.random.default_rng(0)
    for n, m, tasks in [(3, 3, 1), (1, 5, 1), (4, 2, 3), (5, 5, 2)]:
        for draw in (rng.random, lambda size: rng.choice([0.97, 0.99, 1.0], size=size)):
            x, y = draw(size=(n, tasks)), draw(size=(m, tasks))
            assert probability_of_improvement(x, y) == metrics.probability_of_improvement(x, y)
    same = np.array([[0.5], [0.7]])
    assert probability_of_improvement(same, same) == 0.5


def test_probability_of_improvement_on_fixed_data():
    probs = improvement_probabilities({"x": np.array([3.0, 5.0]), "y": np.array([1.0, 4.0]), "z": np.array([3.0, 5.0])})
    assert probs[("x", "y")][0] == pytest.approx(0.75)  # 3 of the 4 pairs favour x
    assert probs[("y", "x")][0] == pytest.approx(0.25)
    assert probs[("x", "z")][0] == pytest.approx(0.5)  # identical runs


def test_unknown_backend_is_refused(tmp_path):
    with pytest.raises(UsageError, match="unknown backend"):
        run_trials(parse_study(TINY).trials, tmp_path, backend="slurm")


def test_sample_efficiency_on_a_fixed_curve(tmp_path):
    from subgoal.experiments.reports.tables import sample_efficiency

    rows = [(50, 0.2), (100, 0.92), (150, 0.96), (200, 0.9), (250, 0.95), (300, 1.0)]
    (tmp_path / "metrics.csv").write_text("episode,success_rate\n" + "".join(f"{e},{s}\n" for e, s in rows))
    assert sample_efficiency(tmp_path, window=1) == (100, 250)
    # the mean of the last two: 0.56, 0.94, 0.93, 0.925, 0.975 -> stays from 300
    assert sample_efficiency(tmp_path, window=2) == (100, 300)
    (tmp_path / "metrics.csv").write_text("episode,success_rate\n50,0.5\n100,0.94\n")
    first, stays = sample_efficiency(tmp_path)
    assert first == 100 and np.isnan(stays)


def test_only_runs_the_matching_trials_and_refuses_a_pattern_matching_none(tmp_path, capsys):
    path = write_study(tmp_path, {**TINY, "seeds": 1})
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--only", "*lr=0.001-s0", "--workers", "1"]) == 0
    assert sorted(p.name for p in (out / "trials").iterdir()) == ["ddqn-her-Empty-5x5-q.lr=0.001-s0"]
    capsys.readouterr()
    assert main(["study", str(path), "--out", str(tmp_path / "none"), "--only", "rcvl-*"]) == 2
    assert "no trial of tiny matches rcvl-*" in capsys.readouterr().err
    assert not (tmp_path / "none").exists()


def test_status_counts_environment_steps_for_trials_with_a_budget(tmp_path, capsys):
    spec = {k: v for k, v in TINY.items() if k != "grid"}
    spec.update(seeds=1, episodes=1000, set={**TINY["set"], "protocol.max_env_steps": 600})
    path, out = write_study(tmp_path, spec), tmp_path / "out"
    capsys.readouterr()
    assert main(["study", str(path), "--out", str(out), "--status"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[1].split() == ["not", "started", "ddqn-her-Empty-5x5-s0", "600", "environment", "steps"]
    assert lines[-1] == "1 not started; 600 environment steps left to train"
    assert main(["study", str(path), "--out", str(out), "--workers", "1"]) == 0
    trained = read_json(out / "trials" / "ddqn-her-Empty-5x5-s0" / "test.json")
    assert trained["env_steps"] >= 600 and trained["episodes_trained"] < 1000  # the budget ended it
    capsys.readouterr()
    assert main(["study", str(path), "--out", str(out), "--status"]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == "1 finished; 0 episodes left to train"


def test_status_names_each_trials_state_and_the_episodes_left_without_running_anything(tmp_path, capsys):
    path = write_study(tmp_path, {**TINY, "seeds": 1, "grid": {"agent.q.lr": [0.0003, 0.001, 0.003, 0.01]}})
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--only", "*lr=0.0003-*", "--only", "*lr=0.001-*"]) == 0
    finished = read_json(out / "trials" / "ddqn-her-Empty-5x5-q.lr=0.0003-s0" / "test.json")["success_rate"]
    interrupted = out / "trials" / "ddqn-her-Empty-5x5-q.lr=0.001-s0"
    (interrupted / "test.json").unlink()  # what a run killed between its last evaluation and its test leaves
    failed = out / "trials" / "ddqn-her-Empty-5x5-q.lr=0.003-s0"
    failed.mkdir(parents=True)  # what run_trial leaves of a trial that failed before it began
    (failed / "error.txt").write_text("Traceback (most recent call last):\nValueError: the world is gone\n")
    listing = sorted(p.name for p in out.rglob("*"))

    def status():
        capsys.readouterr()
        assert main(["study", str(path), "--out", str(out), "--status"]) == 0
        return capsys.readouterr().out.splitlines()

    lines = status()
    assert lines[0] == f"study tiny: 4 of 4 trials in {out}"
    assert lines[1].split() == ["finished", "ddqn-her-Empty-5x5-q.lr=0.0003-s0", "test", "success", f"{finished:.3f}"]
    assert lines[2].split()[:2] == ["interrupted", interrupted.name] and "episode 50 of 50" in lines[2]
    assert lines[3].split()[:2] == ["failed", failed.name] and lines[3].endswith("ValueError: the world is gone")
    assert lines[4].split() == ["not", "started", "ddqn-her-Empty-5x5-q.lr=0.01-s0", "50", "episodes"]
    assert lines[5] == "1 finished, 1 interrupted, 1 failed, 1 not started; 100 episodes left to train"
    # the others are other conditions of its algorithm in its world: its pace, 100 episodes of it
    wall = read_json(out / "trials" / "ddqn-her-Empty-5x5-q.lr=0.0003-s0" / "test.json")["wall_seconds"]
    pace = f"at the pace of this study's finished trials: {core_time(wall / 50 * 100)} of training ("
    assert lines[6].startswith(pace)
    lock = RunLock(interrupted)  # a live process training it
    assert status()[2].split()[:2] == ["running", interrupted.name]
    lock.release()
    assert status()[2].split()[0] == "interrupted"
    assert sorted(p.name for p in out.rglob("*")) == listing  # nothing written, no lock left behind
    assert main(["study", str(path), "--out", str(out), "--status", "--only", "rcvl-*"]) == 2
    saved = out / "trials" / "ddqn-her-Empty-5x5-q.lr=0.0003-s0" / "config.yaml"
    saved.write_text(saved.read_text().replace("window: 0", "window: 4"))  # as if trained under another default
    assert status()[1].endswith(f"{finished:.3f}; ran another configuration than today's: agent.her.window: 4 -> 0")
    report = study_report(out)  # and the report's row says so
    assert "| ddqn-her-Empty-5x5-q.lr=0.0003 * | 1 (0) |" in report
    assert "\n- ddqn-her-Empty-5x5-q.lr=0.0003, seed 0: agent.her.window: 4 -> 0\n" in report


def test_a_longer_run_tested_at_the_horizon_is_adopted_as_the_trial_it_contains(tmp_path, capsys):
    from helpers import train

    spec = {**TINY, "seeds": [0], "grid": {"agent.q.lr": [0.0003]}}
    spec["set"] = {**TINY["set"], "protocol.eval_episodes": 20, "protocol.test_episodes": 50, "protocol.test_at": [25]}
    longer = train(tmp_path, "longer", episodes=75, extra=["--set", "protocol.test_at=[25,50]"])
    exact = train(tmp_path, "exact", episodes=50, extra=["--set", "protocol.test_at=[25]"])
    other_seed = train(tmp_path, "other-seed", episodes=50, seed=1)
    no_interim = train(tmp_path, "no-interim", episodes=50)
    path = write_study(tmp_path, spec)
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--adopt", str(longer)]) == 0
    (trial,) = (out / "trials").iterdir()
    assert "adopted" in capsys.readouterr().out and (trial / "adopted.json").is_file()
    assert metrics_without_wall(trial) == metrics_without_wall(exact)
    assert (trial / "diagnostics.csv").read_text() == (exact / "diagnostics.csv").read_text()  # to episode 50 of 75
    report = study_report(out)  # the row and the list say its wall-clock is the source run's
    assert "| ddqn-her-Empty-5x5-q.lr=0.0003 † | 1 (0) |" in report
    assert f"\n- {trial.name}: {longer}" in report and "do not compare speed" in report

    def without_wall(run):
        return outcome(json.loads((run / "test.json").read_text()))

    assert without_wall(trial) == without_wall(exact)
    # the trial's own earlier test point comes with it, as the exact run wrote it
    assert outcome(json.loads((trial / "test-ep25.json").read_text())) == outcome(
        json.loads((exact / "test-ep25.json").read_text())
    )
    assert main(["study", str(path), "--out", str(tmp_path / "o2"), "--adopt", str(other_seed)]) == 2
    assert "matches no trial" in capsys.readouterr().err and not (tmp_path / "o2").exists()
    assert main(["study", str(path), "--out", str(tmp_path / "o3"), "--adopt", str(no_interim)]) == 2
    err = capsys.readouterr().err.strip()
    assert "holds no test-ep25.json" in err and "\n" not in err and not (tmp_path / "o3").exists()


def test_a_recorded_run_path_is_named_from_its_runs_folder_on():
    from subgoal.experiments.files import archive_name

    assert archive_name("/home/a/repo/results/runs/studies/x/trials/t") == "results/runs/studies/x/trials/t"
    assert archive_name("/srv/frozen4/runs/studies/scale/trials/t") == "runs/studies/scale/trials/t"
    assert archive_name("/tmp/elsewhere/run") == "/tmp/elsewhere/run"


def test_reproduce_runs_the_main_comparison_then_rcrl(tmp_path, monkeypatch, capsys):
    from subgoal.experiments import commands

    ran = []
    monkeypatch.setattr(commands, "_run_study", lambda study, out, args: ran.append((study.name, out)) or 0)
    assert main(["reproduce", "--out", str(tmp_path)]) == 0
    assert ran == [("main-comparison", tmp_path / "main-comparison"), ("rcrl", tmp_path / "rcrl")]
    ran.clear()
    assert main(["reproduce", "--quick", "--out", str(tmp_path)]) == 0
    assert ran == [("main-comparison-quick", tmp_path / "main-comparison-quick")]
    ran.clear()
    assert main(["reproduce", "--only", "rcrl-*", "--out", str(tmp_path)]) == 0
    assert [name for name, _ in ran] == ["rcrl"]
    ran.clear()
    capsys.readouterr()
    for argv in (["--only", "ppo-*"], ["--adopt", str(tmp_path)]):
        assert main(["reproduce", *argv, "--out", str(tmp_path)]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("subgoal reproduce: error:") and "\n" not in err
    assert ran == []


def test_a_report_names_its_directory_when_it_is_not_the_study_name(tmp_path):
    for folder in ("tiny", "tiny-session-1"):
        (tmp_path / folder).mkdir()
        write_study(tmp_path / folder, TINY)
    assert study_report(tmp_path / "tiny").startswith("## Study `tiny`\n")
    assert study_report(tmp_path / "tiny-session-1").startswith("## Study `tiny` (in `tiny-session-1`)\n")


def test_three_seeds_are_shown_as_their_range_not_as_an_interval():
    from subgoal.experiments.reports.study_report import _fmt
    from subgoal.experiments.reports.tables import _cell

    three = [0.344, 0.622, 0.463]
    assert _cell(three, np.random.default_rng(0)) == "0.476 (3 seeds: 0.344–0.622)"
    est = interval_estimates({"a": np.array(three)})["a"]
    assert _fmt(est, values=three) == "0.476 (3 seeds: 0.344–0.622)"
    assert _fmt(interval_estimates({"a": np.array([0.5])})["a"], values=[0.5]) == "0.500"  # one seed: no range
    five = [0.96, 0.97, 0.98, 0.99, 1.0]
    assert "[" in _cell(five, np.random.default_rng(0)) and "seeds" not in _cell(five, np.random.default_rng(0))


def test_a_report_of_a_graph_planner_gives_its_graph_and_planning_time(tmp_path, capsys):
    spec = {**TINY, "algos": ["sorb", "ddqn-her"], "seeds": 1}
    spec.pop("grid")
    path = write_study(tmp_path, spec)
    assert main(["study", str(path), "--out", str(tmp_path / "out"), "--workers", "1"]) == 0
    report = (tmp_path / "out" / "report.md").read_text()
    planner = report.split("The graph planners' final tests")[1].split("\n\n")[1].splitlines()
    assert planner[0].startswith("| condition | graph nodes | graph edges | planning s / episode")
    assert [row.split(" | ")[0] for row in planner[2:]] == ["| sorb-Empty-5x5"]  # the flat baseline has no graph


def test_learning_curves_one_panel_a_world_beyond_two_worlds(tmp_path):
    """Up to two worlds every curve has its panels; more worlds get one success panel each, in rows of
    four, so a many-world study's figure stays legible."""
    from matplotlib.image import imread

    from subgoal.experiments.reports.plots import COMPACT_COLUMNS, DETAILED_WORLDS, panel_figure

    episodes = np.arange(1, 6) * 100.0
    run = {
        "episode": episodes,
        "env_steps": episodes * 20,
        "success_rate": episodes / 500,
        "low_success": episodes / 600,
    }

    def size(n_worlds: int) -> tuple[int, int]:
        groups = {f"World{w}-9x9": {f"a-World{w}-9x9": [run, run]} for w in range(n_worlds)}
        height, width, _ = imread(panel_figure(groups, tmp_path / f"{n_worlds}.png")).shape
        return height, width

    one_row, panel_width = size(1)[0] / 2, size(1)[1] / 2  # two x axes, two curves
    assert size(DETAILED_WORLDS) == (4 * one_row, 2 * panel_width)
    assert size(DETAILED_WORLDS + 1) == (one_row, (DETAILED_WORLDS + 1) * panel_width)
    assert size(COMPACT_COLUMNS + 1) == (2 * one_row, COMPACT_COLUMNS * panel_width)


def test_the_pace_left_counts_a_condition_first_then_its_algorithm_in_its_world_else_says_unknown():
    from types import SimpleNamespace

    from subgoal.experiments.studies.progress import pace_left

    def trial(condition, algo="rcvl", env="Empty-5x5"):
        return SimpleNamespace(condition=condition, algo=algo, env=env)

    done = {"state": "finished", "adopted": False, "budget": 0, "episodes": 100, "episode": 100, "env_steps": 5000}
    trials = [trial("a"), trial("b"), trial("a"), trial("c"), trial("d", env="FourRooms-15x15"), trial("e")]
    states = [
        {**done, "wall_seconds": 3600.0},  # condition a: 36 s an episode
        {**done, "wall_seconds": 360.0},  # condition b: 3.6 s an episode
        {**done, "state": "not started", "episode": 0},  # a: its own pace, 100 episodes
        {**done, "state": "interrupted", "episode": 50},  # c: rcvl's in Empty-5x5, the median 19.8 s, 50 episodes
        {**done, "state": "not started", "episode": 0},  # d: no rcvl trial finished in FourRooms-15x15
        {**done, "adopted": True, "wall_seconds": 1.0},  # adopted: another study's pace, not counted
    ]
    text = pace_left(trials, states)
    assert text.startswith(f"at the pace of this study's finished trials: {core_time(3600 + 19.8 * 50)} of training")
    assert ", and 1 trial(s) with no finished trial of their algorithm in their world" in text
    assert pace_left(trials[4:5], states[4:5]) == ""
