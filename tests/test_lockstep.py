"""Greedy episodes in lock step: reads shared, answers routed, and a test equal to its episodes one at a time."""

from __future__ import annotations

import numpy as np
import pytest

from subgoal.algorithms import build_algorithm
from subgoal.experiments.runs.trainer import make_world
from subgoal.experiments.setup import resolve_config
from subgoal.hierarchy.lockstep import Read, alone, answered, in_lock_step


class Counted:
    """A row-wise function that counts its calls and the rows it was given."""

    def __init__(self):
        self.calls, self.rows = 0, 0

    def __call__(self, x, y, scale=1):
        self.calls += 1
        self.rows += np.size(x)
        return (np.asarray(x) * 10 + np.asarray(y)) * scale


def episode(f: Counted, g: Counted, k: int):
    """Reads of ``f`` (a scalar, then an array of k + 1 rows), one of ``g`` with a fixed argument."""
    one = yield Read(f, (k, 1))
    many = yield Read(f, (np.arange(k + 1), np.full(k + 1, k)))
    scaled = yield Read(g, (k, 0), (2,))
    part = yield from answered(int(one) + 1)  # a value that needed no read
    more = yield from answered(x for x in [])  # a generator that read nothing
    assert more is None
    return part, many.tolist(), int(scaled)


def test_reads_of_one_function_are_answered_in_one_call_each_round():
    f, g = Counted(), Counted()
    together = in_lock_step([episode(f, g, k) for k in range(4)])
    assert (f.calls, f.rows, g.calls) == (2, 4 + (1 + 2 + 3 + 4), 1)
    f_alone, g_alone = Counted(), Counted()
    assert together == [alone(episode(f_alone, g_alone, k)) for k in range(4)]
    assert together[2] == (22, [2, 12, 22], 40)
    assert f_alone.calls == 8  # alone: every read its own call


def test_reads_that_differ_in_their_fixed_arguments_are_not_shared():
    f = Counted()

    def scaled(k):
        return (yield Read(f, (k, 0), (k % 2 + 1,)))

    assert in_lock_step([scaled(k) for k in range(4)]) == [0, 20, 20, 60]
    assert f.calls == 2


def test_episodes_of_different_lengths_end_on_their_own():
    f = Counted()

    def reads(n):
        total = 0
        for i in range(n):
            total += int((yield Read(f, (i, 0))))
        return total

    assert in_lock_step([reads(n) for n in (0, 3, 1)]) == [0, 30, 0]
    assert f.calls == 3


@pytest.mark.parametrize(
    "algo,env,episodes",
    [("rcvl", "FourRooms-10x10", 150), ("lrgp", "FourRooms-5x5", 100), ("rcrl", "FourRooms-5x5", 100)],
)
def test_a_test_in_lock_step_is_its_episodes_run_one_at_a_time(algo, env, episodes):
    """A batch's products round unlike one row's, so a decision within float32 rounding of a tie
    could part; at most one episode in fifty may (measured: none of 200 here and none of 500 on
    FourRooms-15x15)."""
    cfg = resolve_config(algo, env=env)
    world, _ = make_world(cfg)
    agent = build_algorithm(algo, world, cfg.agent, 0)
    agent.prepare()
    for e in range(episodes):
        agent.train_episode(e)
    starts, goals = world.sample_start_goal(np.random.default_rng(1), 200)
    streams = np.random.default_rng(2).spawn(len(starts))
    records = [
        agent.runner.run(int(s), int(g), 0.0, train=False, test_rng=r) for s, g, r in zip(starts, goals, streams)
    ]
    agent.learners.low.forget_q()
    result = agent.test(starts, goals, np.random.default_rng(2))
    parted = (result.steps != [r.steps for r in records]) | (result.success != [r.success for r in records])
    assert 0 < result.success.mean() < 1  # a test that decides something
    assert parted.sum() <= len(starts) // 50
    assert abs(result.success.mean() - np.mean([r.success for r in records])) <= 0.02


def test_training_never_acts_on_rows_a_test_read_in_batches():
    cfg = resolve_config("rcvl", env="FourRooms-5x5")
    world, _ = make_world(cfg)
    agent = build_algorithm("rcvl", world, cfg.agent, 0)
    for e in range(20):
        agent.train_episode(e)
    starts, goals = world.sample_start_goal(np.random.default_rng(1), 20)
    agent.test(starts, goals, np.random.default_rng(2))
    assert agent.learners.low.known_q(int(starts[0]), int(goals[0])) is None
