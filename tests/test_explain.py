"""A configuration that explains itself: every key has a meaning and a source, a sized run says
what the size rule set, and measured-and-rejected levers stay out of --print-config."""

from __future__ import annotations

import pytest
import yaml

from subgoal.algorithms import ALGORITHMS
from subgoal.cli import main
from subgoal.experiments.explain import key_infos
from subgoal.experiments.setup import resolve_config


@pytest.mark.parametrize("algo", sorted(ALGORITHMS))
def test_every_key_of_every_algorithm_has_a_meaning(algo):
    env = "FourRooms-31x31" if "grid" in ALGORITHMS[algo].cls.kinds else "PointMaze_Medium-v3"
    infos = key_infos(resolve_config(algo, env=env))
    assert [i.key for i in infos if i.meaning == "(undocumented)"] == []
    assert all(i.source for i in infos) and len({i.key for i in infos}) == len(infos)


def test_explain_lists_every_key_with_its_flags(capsys):
    assert main(["train", "--algo", "rcvl", "--env", "FourRooms-31x31", "--explain"]) == 0
    out = capsys.readouterr().out
    lines = {line.split(" = ")[0]: line for line in out.splitlines() if " = " in line}
    assert len(lines) == len(key_infos(resolve_config("rcvl", env="FourRooms-31x31")))
    assert "[sized]" in lines["agent.high_horizon"] and "Table A.2" in lines["agent.high_horizon"]
    assert "[test-time]" in lines["agent.shortcut"] and "[sized]" not in lines["agent.radius"]
    assert "experimental" in out


def test_a_default_an_algorithm_sets_on_a_shared_learner_names_the_algorithm_as_its_source():
    rcvl = {i.key: i for i in key_infos(resolve_config("rcvl", env="FourRooms-15x15"))}
    assert rcvl["agent.low.lr"].value == 1e-3 and rcvl["agent.low.lr"].source == "ours: RCVLConfig.low"
    assert rcvl["agent.high.policy_every"].source == "ours: RCVLConfig.high"
    assert rcvl["agent.low.tau"].source == "thesis Table A.3"  # a default RCVL leaves as the learner's
    thesis = {i.key: i for i in key_infos(resolve_config("rcvl", preset="thesis", env="FourRooms-15x15"))}
    assert thesis["agent.low.lr"].value == 3e-4 and thesis["agent.low.lr"].source == "thesis Table A.3"
    lrgp = {i.key: i for i in key_infos(resolve_config("lrgp", env="FourRooms-15x15"))}
    assert lrgp["agent.low.lr"].value == 3e-4 and lrgp["agent.low.lr"].source == "thesis Table A.3"


def test_print_config_hides_rejected_levers_at_their_defaults(capsys):
    assert main(["train", "--algo", "rcvl", "--print-config"]) == 0
    shown = yaml.safe_load(capsys.readouterr().out)
    assert "high_step_cost" not in shown["agent"] and "expectile" not in shown["agent"]["high"]
    assert main(["train", "--algo", "rcvl", "--print-config", "--set", "agent.high_step_cost=0.5"]) == 0
    assert yaml.safe_load(capsys.readouterr().out)["agent"]["high_step_cost"] == 0.5


def test_a_sized_run_says_once_which_keys_the_rule_set(tmp_path, capsys):
    argv = ["train", "--algo", "rcvl", "--env", "FourRooms-31x31", "--episodes", "1", "--quiet"]
    argv += [
        "--set",
        "protocol.eval_every=1",
        "--set",
        "protocol.checkpoint_every=1",
        "--set",
        "protocol.test_episodes=2",
    ]
    assert main([*argv, "--out", str(tmp_path / "a"), "--set", "agent.high_horizon=20"]) == 0
    err = capsys.readouterr().err
    assert err.count("size rule set") == 1 and "agent.low.gamma=0.98" in err
    assert "agent.high_horizon" not in err  # overridden: the rule did not set it
    small = ["train", "--algo", "rcvl", "--env", "FourRooms-15x15", "--episodes", "1", "--quiet", *argv[8:]]
    assert main([*small, "--out", str(tmp_path / "b")]) == 0
    assert "size rule" not in capsys.readouterr().err


def test_listings_leave_out_the_low_level_of_the_other_kind_of_world(capsys):
    for env, idle, active in (
        ("FourRooms-15x15", "low_continuous", "low"),
        ("PointMaze_Medium-v3", "low", "low_continuous"),
    ):
        assert main(["train", "--algo", "rcvl", "--env", env, "--print-config"]) == 0
        agent = yaml.safe_load(capsys.readouterr().out)["agent"]
        assert idle not in agent and active in agent
        keys = {i.key for i in key_infos(resolve_config("rcvl", env=env))}
        assert not any(k.startswith(f"agent.{idle}.") for k in keys) and any(
            k.startswith(f"agent.{active}.") for k in keys
        )
