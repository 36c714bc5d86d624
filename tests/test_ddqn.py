"""DDQN, HER, replay buffer and exploration schedule."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from subgoal.learners.ddqn import DDQNConfig, GoalDDQN
from subgoal.learners.her import HERConfig, future_relabel
from subgoal.learners.replay import ReplayBuffer
from subgoal.learners.schedules import EpsilonConfig
from subgoal.worlds import World, resolve_layout


def test_epsilon_schedule_matches_the_original():
    eps = EpsilonConfig()
    assert eps(0) == pytest.approx(0.65)
    assert eps(1000) == pytest.approx(0.1 + 0.55 * 0.9994**1000)
    assert eps(5000) == pytest.approx(0.127, abs=1e-3)
    assert eps(10000) == pytest.approx(0.101, abs=1e-3)
    with pytest.raises(ValueError, match="eps_max"):
        EpsilonConfig(eps_max=1.5).validate()


def test_buffer_wraps_around_and_keeps_the_newest():
    buf = ReplayBuffer(5, {"x": np.int64})
    buf.add(x=np.arange(3))
    buf.add(x=np.arange(3, 7))
    assert len(buf) == 5 and buf.position == 2
    assert sorted(buf.data["x"].tolist()) == [2, 3, 4, 5, 6]
    buf.add(x=np.arange(10, 22))  # more than the capacity at once
    assert sorted(buf.data["x"].tolist()) == [17, 18, 19, 20, 21]
    rng = np.random.default_rng(0)
    assert set(buf.sample(rng, 100)["x"].tolist()) <= {17, 18, 19, 20, 21}


def test_buffer_sampling_is_seeded_and_state_round_trips():
    buf = ReplayBuffer(8, {"x": np.int32, "y": np.float32})
    buf.add(x=np.arange(6), y=np.arange(6) / 2)
    a = buf.sample(np.random.default_rng(3), 10)["x"]
    b = buf.sample(np.random.default_rng(3), 10)["x"]
    assert np.array_equal(a, b)
    other = ReplayBuffer(8, {"x": np.int32, "y": np.float32})
    other.load_state_dict(buf.state_dict())
    assert other.size == 6 and other.position == 6
    assert np.array_equal(other.data["y"][:6], buf.data["y"][:6])


def test_her_relabels_a_hand_built_episode():
    # next states achieve goals 10, 11, 12, 13; the episode's goal was never reached
    next_goal = np.array([10, 11, 12, 13])
    done = np.zeros(4, dtype=bool)

    class Fixed:  # the future index picks the last transition, then the transition itself
        def __init__(self, u):
            self.u = np.asarray(u)

        def random(self, n):
            return self.u[:n]

    out = future_relabel(next_goal, done, HERConfig(relabels=1), Fixed([0.999, 0.0, 0.999, 0.0]))
    assert out["index"].tolist() == [0, 1, 2, 3]
    assert out["goal"].tolist() == [13, 11, 13, 13]
    assert out["reward"].tolist() == [-1.0, 0.0, -1.0, 0.0]
    assert out["done"].tolist() == [False, True, False, True]  # reaching the new goal is terminal

    buggy = future_relabel(next_goal, done, HERConfig(relabels=1, terminal_on_success=False), Fixed([0.0] * 4))
    assert buggy["reward"].tolist() == [0.0] * 4 and not buggy["done"].any()  # the original's flags

    strict = future_relabel(next_goal, done, HERConfig(relabels=2, include_self=False), Fixed([0.0] * 6))
    assert strict["index"].tolist() == [0, 0, 1, 1, 2, 2]  # the last transition has no strict future
    assert strict["goal"].tolist() == [11, 11, 12, 12, 13, 13]
    assert future_relabel(next_goal, done, HERConfig(relabels=0), np.random.default_rng(0)) is None


def test_her_future_goals_stay_in_the_future():
    rng = np.random.default_rng(0)
    next_goal = np.arange(50)
    out = future_relabel(next_goal, np.zeros(50, bool), HERConfig(relabels=4), rng)
    assert np.all(out["goal"] >= out["index"])
    assert len(out["index"]) == 200
    near = future_relabel(next_goal, np.zeros(50, bool), HERConfig(relabels=4, window=3), rng)
    ahead = near["goal"] - near["index"]  # goal ids are the transitions' indices here
    assert ahead.min() == 0 and ahead.max() == 2 and len(near["index"]) == 200  # the next three, its own included
    assert np.all(near["goal"] < 50)
    with pytest.raises(ValueError, match="her.window"):
        HERConfig(window=-1).validate()


def _set_output(net, bias):
    with torch.no_grad():
        for layer in net:
            if isinstance(layer, torch.nn.Linear):
                layer.weight.zero_()
                layer.bias.zero_()
        net[-1].bias.copy_(torch.tensor(bias))


def test_double_q_target_on_a_tiny_mdp():
    """The online net picks the next action (1), the target net values it (1.0, not its max 5.0)."""
    world = World(resolve_layout("Empty-5x5"))
    agent = GoalDDQN(world, DDQNConfig(hidden=(8,), gamma=0.5), np.random.default_rng(0))
    _set_output(agent.q, [0.0, 10.0, 0.0])
    _set_output(agent.q_target, [5.0, 1.0, 2.0])
    batch = {
        "state": np.array([0, 0]),
        "action": np.array([2, 2], np.int8),
        "reward": np.array([-1.0, 0.0], np.float32),
        "next_state": np.array([4, 4]),
        "goal": np.array([7, 7]),
        "done": np.array([False, True]),
    }
    target = agent.td_target(batch)
    assert target.tolist() == pytest.approx([-1.0 + 0.5 * 1.0, 0.0])  # a terminal step does not bootstrap


def test_double_q_learns_a_two_step_chain_value():
    """gamma = 1, reward -1 per step and 0 on arrival: Q(s, forward) -> -(steps to goal - 1)."""
    world = World(resolve_layout("Empty-5x5"))
    agent = GoalDDQN(world, DDQNConfig(hidden=(32, 32), lr=3e-3, batch_size=32, tau=0.05), np.random.default_rng(1))
    a, b, c = world.pose_id(0, 0, 0), world.pose_id(1, 0, 0), world.pose_id(2, 0, 0)
    # all three actions from a and b, with the true next poses
    states, actions, nexts = [], [], []
    for p in (a, b):
        for act in range(3):
            states.append(p)
            actions.append(act)
            nexts.append(int(world.next_pose[p, act]))
    states, nexts = np.array(states), np.array(nexts)
    done = nexts == c
    agent.store(states, np.array(actions, np.int8), done - 1.0, nexts, np.full(6, c), done)
    for _ in range(400):
        agent.update(5)
    q = agent.q_values([a, b], [c, c])
    assert q[1, 2] == pytest.approx(0.0, abs=0.1)  # the step that reaches the goal earns 0 and ends
    assert q[0, 2] == pytest.approx(-1.0, abs=0.2)


def test_config_validation():
    for bad, match in [({"batch_size": 0}, "batch_size"), ({"tau": 0.0}, "tau"), ({"encoding": "x"}, "encoding")]:
        with pytest.raises(ValueError, match=match):
            DDQNConfig(**bad).validate()


@pytest.mark.parametrize("gamma", [1.0, 0.95])
def test_steps_in_bulk_are_the_per_call_steps(gamma):
    """The planner's torch path over many pairs, across its chunk boundaries, reads the same
    steps as acting's numpy copy of the weights (to float32 rounding)."""
    world = World(resolve_layout("FourRooms-15x15"))
    agent = GoalDDQN(world, DDQNConfig(gamma=gamma), np.random.default_rng(0))
    rng = np.random.default_rng(1)
    poses = rng.integers(world.n_poses, size=10_000)
    goals = rng.integers(world.n_goals, size=10_000)
    bulk = agent.expected_steps_in_bulk(poses, goals, chunk=4096)
    np.testing.assert_allclose(bulk, agent.expected_steps(poses, goals), rtol=1e-5, atol=1e-5)
    assert bulk.shape == (10_000,) and np.ptp(bulk) > 0  # the pairs differ: not one value broadcast
