"""RCRL: the starting-states list of Algorithm 3, roll-outs, and the levelled repair."""

from __future__ import annotations

import pytest
from test_hierarchy import OptimalLow, script_low

from subgoal.algorithms.rcrl import RCRL, RCRLConfig
from subgoal.experiments.reports.paths import moved_by_hand
from subgoal.experiments.runs.trainer import Trainer
from subgoal.worlds import World, resolve_layout


def scripted(levelled: bool):
    world = World(resolve_layout("Empty-15x15"))
    algo = RCRL(world, RCRLConfig(levelled=levelled), seed=0)
    script_low(algo, OptimalLow(world).act)
    s1, s3, s2, g = (world.pose_id(x, 0, 0) for x in (0, 4, 8, 12))
    for a, b in ((s2, g), (s3, s2), (s1, s3)):  # the legs one low run can make
        algo.learners.reachable.add_run([a, b])
    algo.proposer.allowed[:] = True
    script = iter([s2, s3])

    def propose(state, target, ctx):
        subgoal = next(script)
        return subgoal, int(algo.learners.high.grid_ids([subgoal])[0])

    algo.proposer.propose = propose
    return algo, world, (s1, s3, s2, g)


def distinct(seq):
    out = []
    for x in seq:
        if not out or out[-1] != x:
            out.append(x)
    return out


@pytest.mark.parametrize("levelled", [False, True])
def test_starting_states_list_follows_algorithm_3(levelled):
    algo, world, (s1, s3, s2, g) = scripted(levelled)
    rec = algo.runner.run(s1, g, eps=0.0, train=True, record_frames=True)
    assert rec.success and rec.proposals == 2 and rec.steps == 12
    # starting_states_list without its last element (the episode start), step by step:
    # insert s2 -> solve s2..g, pop g -> insert s3 -> solve s3..s2, pop s2 -> solve s1..s3 -> [s1]
    assert distinct([tuple(st) for _, st in rec.frames]) == [(), (g, s2), (s2,), (s2, s3), (s3,)]
    # the agent is moved by hand: to s2, back to s1, to s3, back to s1
    moved = [p for p, _ in rec.frames]
    assert moved[1] == s2 and s1 in moved[2:] and s3 in moved
    assert len(rec.low_states) == 12 and rec.low_pieces == [0, 4, 8]


def test_levelled_chains_are_continuous_and_the_plain_ones_are_not():
    algo, _, (s1, s3, s2, g) = scripted(levelled=True)
    rec = algo.runner.run(s1, g, eps=0.0, train=True)
    chains = sorted((c.states, c.starts) for c in rec.chains)
    assert chains == sorted([([s2, g], [s2]), ([s3, s2], [s3]), ([s1, s3], [s1])])
    for c in rec.chains:  # every run starts where the previous one of its level ended
        assert c.starts == c.states[:-1]
    plain, _, _ = scripted(levelled=False)
    rec = plain.runner.run(s1, g, eps=0.0, train=True)
    # rolled out at the second proposal, then at the end: the second accumulation spans a fold-back
    assert [(c.states, c.starts) for c in rec.chains] == [([s2, g], [s2]), ([s3, s2, s3], [s3, s1])]


def test_experience_is_never_carried_into_the_next_episode():
    world = World(resolve_layout("Empty-5x5"))
    algo = RCRL(world, RCRLConfig(), seed=1)
    for episode in range(30):
        size_before = len(algo.learners.low.buffer)
        start, goal = world.sample_start_goal(algo.rngs["episodes"])
        rec = algo.runner.run(start, goal, algo.cfg.epsilon(episode), train=True)
        algo.learners.store(rec)
        algo.proposer.observe(rec)
        assert len(rec.low_states) == rec.steps  # this episode's transitions, all of them
        stored = len(algo.learners.low.buffer) - size_before
        assert rec.steps <= stored <= 2 * rec.steps  # each once, plus at most one hindsight copy
        visited = set(rec.low_states) | set(rec.low_next)  # run starts (proposals too) and ends
        for chain in rec.chains:  # high-level steps of this episode only
            assert set(chain.states) <= visited


def test_rcrl_config_validation():
    with pytest.raises(ValueError, match="max_resample"):
        RCRLConfig(max_resample=-1).validate()
    with pytest.raises(ValueError, match="goal_mode"):
        RCRLConfig(goal_mode="position").validate()


def test_real_runs_keep_continuous_chains_only_when_levelled(tmp_path):
    """The thesis's diagnosis (§6.1.1) on real training: Algorithm 3's one accumulation spans the
    repositionings, so its high-level chains hold runs that do not start where the one before ended;
    one chain per recursion depth (§6.1.2) keeps every chain continuous. 100 episodes each, seed 0."""
    from helpers import FAST

    from subgoal.experiments.config import parse_set
    from subgoal.experiments.setup import resolve_config

    broken = {}
    for preset in ("default", "levelled"):
        sets = [item for item in FAST if "=" in item] + ["protocol.episodes=100"]
        cfg = resolve_config("rcrl", preset=preset, env="Empty-5x5", overrides=parse_set(sets))
        trainer = Trainer.create(cfg, tmp_path / preset, quiet=True)
        chains, run = [], trainer.algo.runner.run

        def recording(*args, run=run, chains=chains, **kwargs):
            record = run(*args, **kwargs)
            chains.extend(record.chains)
            return record

        trainer.algo.runner.run = recording
        assert trainer.train()["episodes_trained"] == 100
        assert chains
        broken[preset] = sum(c.starts is not None and c.starts != c.states[:-1] for c in chains)
    assert broken["levelled"] == 0
    assert broken["default"] > 0, broken


def test_path_pictures_tell_moves_by_hand_from_steps():
    """The scripted episode is moved by hand onto each proposal and back at each fold: the picture
    draws those moves apart and counts only the steps the episode took."""
    algo, world, _ = scripted(levelled=False)
    start, goal = world.pose_id(0, 0, 0), world.pose_id(12, 0, 0)
    record = algo.runner.run(start, goal, 0.0, train=False, record_frames=True)
    poses = [p for p, _ in record.frames]
    moved = moved_by_hand(world, poses)
    assert record.success and moved.sum() >= 2
    assert len(poses) - 1 - moved.sum() == record.steps
    assert not moved_by_hand(world, [start, world.next_pose[start, 2], world.next_pose[start, 2]]).any()
