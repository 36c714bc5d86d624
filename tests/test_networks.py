"""Networks and encodings."""

from __future__ import annotations

import numpy as np
import torch

from subgoal.learners.networks import Encoder, EnsembleMLP, hat_features
from subgoal.worlds import World, resolve_layout


def test_ensemble_members_are_independent_mlps():
    torch.manual_seed(0)
    net = EnsembleMLP(2, 5, (8, 8), 1)
    x = torch.randn(7, 5)
    out = net(x)
    assert out.shape == (2, 7, 1)
    for k in range(2):
        h = x
        for i, (w, b) in enumerate(zip(net.weights, net.biases)):
            h = h @ w[k] + b[k, 0]
            if i < len(net.weights) - 1:
                h = torch.relu(h)
        assert torch.allclose(out[k], h, atol=1e-6)
    assert not torch.equal(net.weights[0][0], net.weights[0][1])  # initialised independently


def test_encodings():
    world = World(resolve_layout("FourRooms-15x15"))
    raw, onehot = Encoder(world, "raw"), Encoder(world, "onehot")
    p = world.pose_id(14, 7 - 4, 3)
    assert raw.states([p]).tolist() == [[14.0, 3.0, 3.0]]
    assert np.allclose(onehot.states([p]).numpy(), [[1.0, 3 / 14, 0, 0, 0, 1]])
    pos = Encoder(World(resolve_layout("FourRooms-15x15"), "position"), "onehot")
    assert pos.goal_dim == 2 and pos.pose_dim == 6
    grid = Encoder(world, "grid").states([p]).numpy()[0]  # one weight per column, row, direction
    assert grid.shape == (15 + 15 + 4,) and grid.sum() == 3
    assert grid[14] == 1 and grid[15 + 3] == 1 and grid[30 + 3] == 1


def test_hat_features_are_one_hot_at_cell_centres_and_shared_between_them():
    assert hat_features(np.array([2.5]), 5).tolist() == [[0, 0, 1, 0, 0]]
    assert np.allclose(hat_features(np.array([2.75]), 5), [[0, 0, 0.75, 0.25, 0]])
    assert np.allclose(hat_features(np.array([0.1]), 3), [[0.6, 0, 0]])  # the box's edge, before the first centre


def test_numpy_critic_scores_equal_the_torch_critics_and_follow_updates():
    from subgoal.learners.sac import GoalSAC, SACConfig

    world = World(resolve_layout("FourRooms-10x10"), "pose")
    rng = np.random.default_rng(0)
    torch.manual_seed(0)
    sac = GoalSAC(world, SACConfig(hidden=(32, 32), batch_size=16), rng)
    n = 40
    states, subgoals, goals = (rng.integers(0, world.n_poses, n) for _ in range(3))
    rewards = -(np.arange(n) % 5).astype(np.float32)
    sac.store(states, sac.grid_ids(subgoals), rewards, states, goals, np.ones(n, dtype=bool))

    def torch_scores():
        with torch.no_grad():
            actions = sac.action_table[torch.from_numpy(sac.grid_ids(subgoals))]
            return sac.critics(torch.cat([sac.encoder.inputs(states, goals), actions], 1)).squeeze(2).numpy()

    for _ in range(2):  # before and after gradient steps: the numpy copy must follow the weights
        q1, q2 = torch_scores()
        np.testing.assert_allclose(sac.q_values(states, subgoals, goals, "q1"), q1, rtol=1e-5, atol=1e-5)
        np.testing.assert_allclose(
            sac.q_values(states, subgoals, goals, "min"), np.minimum(q1, q2), rtol=1e-5, atol=1e-5
        )
        np.testing.assert_allclose(sac.q_values(states, subgoals, goals, "mean"), (q1 + q2) / 2, rtol=1e-5, atol=1e-5)
        sac.update(3)


def test_the_critics_expectile_leans_toward_the_better_returns_and_05_is_their_mean():
    """One (state, subgoal, goal) seen with returns -1 (30%) and -3 (70%): the mean squared error
    learns their mean, -2.4; the 0.9-expectile solves 0.9 * 0.3 (-1 - e) = 0.1 * 0.7 (e + 3), e = -24/17."""
    from subgoal.learners.sac import GoalSAC, SACConfig

    world = World(resolve_layout("FourRooms-10x10"), "pose")
    learned = {}
    for expectile in (0.5, 0.9):
        rng = np.random.default_rng(0)
        torch.manual_seed(0)
        sac = GoalSAC(world, SACConfig(hidden=(32, 32), batch_size=100, lr=3e-3, expectile=expectile), rng)
        n = 100
        state, subgoal, goal = np.full(n, 5), np.full(n, 17), np.full(n, 30)
        rewards = np.where(np.arange(n) < 30, -1.0, -3.0).astype(np.float32)
        sac.store(state, sac.grid_ids(subgoal), rewards, state, goal, np.ones(n, dtype=bool))
        sac.update(600)
        learned[expectile] = sac.q_values(state[:1], subgoal[:1], goal[:1], "mean")[0]
    assert abs(learned[0.5] - (-2.4)) < 0.1
    assert abs(learned[0.9] - (-24 / 17)) < 0.1
