"""The Python API: the same runs as the command line, and an agent that acts in a Gymnasium env."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from helpers import metrics_without_wall, outcome, train

import subgoal
from subgoal.errors import UsageError

SMALL = {"protocol.eval_every": 25, "protocol.eval_episodes": 20, "protocol.test_episodes": 50}


def test_api_train_is_the_cli_run(tmp_path):
    cli = train(tmp_path, "cli", algo="ddqn-her", env="Empty-5x5", episodes=75)
    run = subgoal.train(
        "ddqn-her", "Empty-5x5", episodes=75, seed=0, out=tmp_path / "api", protocol={"checkpoint_every": 25}, **SMALL
    )
    assert metrics_without_wall(run.path) == metrics_without_wall(cli)
    assert run.test["success_rate"] == json.loads((cli / "test.json").read_text())["success_rate"]
    assert list(run.metrics["episode"]) == [25, 50, 75]
    again = subgoal.load(run.path)
    assert again.episodes_trained == 75 and again.config.agent.her.relabels == 1
    first, second = (outcome(again.evaluate(episodes=40, seed=3)) for _ in range(2))
    assert first["test_episodes"] == 40 and first == second  # the same draws, the same agent
    with pytest.raises(UsageError, match="unknown config key"):
        subgoal.train("ddqn", "Empty-5x5", episodes=5, out=tmp_path / "bad", **{"agent.q.nope": 1})


@pytest.mark.parametrize("algo", ["rcvl", "ddqn-her"])
def test_run_act_walks_the_agents_own_greedy_episode_in_gymnasium(tmp_path, algo):
    run = subgoal.train(algo, "FourRooms-5x5", episodes=150, seed=0, out=tmp_path / algo, **SMALL)
    env = gym.make("subgoal/FourRooms-5x5-v0")
    world, algorithm = run._trainer.world, run._trainer.algo
    for episode in range(5):
        obs, _ = env.reset(seed=episode)
        start, goal = world.pose_of(obs["state"].tolist()), world.goal_id(obs["goal"].tolist())
        expected = algorithm.trace(start, goal, np.random.default_rng([0, 0x5EED]))  # Run.reset's stream
        run.reset()
        poses, done = [start], False
        while not done and len(poses) < len(expected.poses):
            obs, _, terminated, truncated, _ = env.step(run.act(obs))
            poses.append(world.pose_of(obs["state"].tolist()))
            done = terminated or truncated
        assert poses == expected.poses  # the hierarchy's decisions, step by step through the env


def test_rcrl_cannot_act_in_an_environment(tmp_path):
    run = subgoal.train("rcrl", "Empty-5x5", episodes=25, out=tmp_path / "rcrl", **SMALL)
    obs, _ = gym.make("subgoal/Empty-5x5-v0").reset(seed=0)
    with pytest.raises(UsageError, match="manual positioning"):
        run.act(obs)


@pytest.mark.parametrize("world", ["FourRooms-15x15", "map file"])
def test_the_example_trains_loads_and_rolls_out(tmp_path, world):
    script = Path(__file__).resolve().parent.parent / "examples" / "train_and_roll_out.py"
    if world == "map file":
        world = str(tmp_path / "my-map.txt")
        Path(world).write_text("#########\n#...#...#\n#.......#\n#...#...#\n#########\n")
    out = subprocess.run(
        [sys.executable, str(script), "--episodes", "100", "--out", str(tmp_path / "example"), "--env", world],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert out.returncode == 0, out.stderr
    assert "final test:" in out.stdout and "rolled out:" in out.stdout
    assert (tmp_path / "example" / "test.json").is_file()


def test_overrides_merge_dotted_keys_and_nested_dicts_at_every_depth():
    from subgoal.api import _nested

    given = {"agent": {"q": {"hidden": [8]}}, "agent.q.lr": 0.1, "agent.high.alpha": 0.5}
    assert _nested(given) == {"agent": {"q": {"hidden": [8], "lr": 0.1}, "high": {"alpha": 0.5}}}
    assert given["agent"] == {"q": {"hidden": [8]}}  # the caller's dicts are left as they were


def test_an_agent_of_new_parts_trains_by_name(tmp_path, monkeypatch):
    """The parts compose: RCVL's goal stack and learners with a proposer of one's own, registered
    and trained through the front door like a built-in algorithm."""
    import subgoal.algorithms
    from subgoal.algorithms.goal_stack import GoalStackRunner
    from subgoal.algorithms.hierarchical import HierarchicalAgent
    from subgoal.algorithms.proposers import actor_proposal
    from subgoal.algorithms.rcvl import RCVLConfig, VicinityProposer
    from subgoal.worlds.core import N_DIRS

    class FirstCandidate(VicinityProposer):
        """The vicinity's lowest pose id off the current cell, however it is valued."""

        def propose(self, state, target, ctx):
            candidates = self.vicinity.candidates(int(self.world.goal_cell(target)))
            candidates = candidates[candidates // N_DIRS != state // N_DIRS]
            if len(candidates) == 0:
                return actor_proposal(self.high, state, target, ctx, lambda sg: sg < 0)
            self.used += 1
            return int(candidates[0]), int(self.high.grid_ids(candidates[:1])[0])

    class FirstCandidateAgent(HierarchicalAgent):
        name = "rcvl-first"

        def __init__(self, world, cfg, seed):
            super().__init__(world, cfg, seed)
            self.compose(FirstCandidate(world, self.learners.high, self.learners.low, cfg), GoalStackRunner)
            self.proposer.used = 0

    monkeypatch.setattr(subgoal.algorithms, "ALGORITHMS", dict(subgoal.algorithms.ALGORITHMS))  # undone afterwards
    subgoal.register_algorithm("rcvl-first", FirstCandidateAgent, RCVLConfig, "RCVL's parts, the first candidate")
    with pytest.raises(ValueError, match="already registered"):
        subgoal.register_algorithm("rcvl", FirstCandidateAgent, RCVLConfig, "taken")
    run = subgoal.train("rcvl-first", "FourRooms-5x5", episodes=60, out=tmp_path / "first", **SMALL)
    assert run.config.algo == "rcvl-first" and run.test["episodes_trained"] == 60
    agent = run._trainer.algo  # as loaded from the run's checkpoint, its vicinity memory with it
    assert isinstance(agent, FirstCandidateAgent) and agent.proposer.vicinity.mean_size() > 0
    assert np.isfinite(run.evaluate(episodes=20)["success_rate"]) and agent.proposer.used > 0
    assert subgoal.load(tmp_path / "first").episodes_trained == 60
