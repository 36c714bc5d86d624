"""The hand-written gradient steps (learners/kernels.py) against autograd on the same weights."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import torch
from torch import nn

from subgoal.learners.ddqn import DDQNConfig, GoalDDQN
from subgoal.learners.kernels import MLPKernel, adamw_step
from subgoal.learners.networks import EnsembleMLP, mlp
from subgoal.learners.sac import LOG_STD_MAX, LOG_STD_MIN, GoalSAC, SACConfig
from subgoal.worlds import World, resolve_layout
from subgoal.worlds.core import N_DIRS

ATOL = 1e-5


def grads(module: nn.Module) -> list[torch.Tensor]:
    return [p.grad.clone() for p in module.parameters()]


def assert_close(a: list[torch.Tensor], b: list[torch.Tensor], atol: float = ATOL) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b):
        torch.testing.assert_close(x, y, atol=atol, rtol=1e-4)


@pytest.mark.parametrize("kind", ["sequential", "ensemble", "twin critics"])
def test_kernel_gradients_equal_autograd_on_the_first_rows(kind):
    torch.manual_seed(0)
    n_out = 1 if kind == "twin critics" else 3
    net = mlp(7, (16, 16), n_out) if kind == "sequential" else EnsembleMLP(2, 7, (16, 16), n_out)
    reference = copy.deepcopy(net)
    x = torch.randn(10, 7, requires_grad=True)
    d_out = torch.randn(1 if kind == "sequential" else 2, 6, n_out)  # gradient at the first 6 of 10 rows

    out = reference(x)
    out = out.unsqueeze(0) if kind == "sequential" else out
    (out[:, :6] * d_out).sum().backward()

    kernel = MLPKernel.of(net)
    torch.testing.assert_close(kernel.forward(x.detach()), out.detach())
    d_x = kernel.backward(d_out, input_grad=True)
    assert_close(grads(net), grads(reference))
    torch.testing.assert_close(d_x, x.grad[:6], atol=ATOL, rtol=1e-4)


def test_the_direct_fused_adamw_step_is_the_optimizers_step():
    torch.manual_seed(0)
    a, b = mlp(4, (8,), 2), mlp(4, (8,), 2)
    b.load_state_dict(a.state_dict())
    opt_a = torch.optim.AdamW(a.parameters(), lr=1e-2, weight_decay=0.01, fused=True)
    opt_b = torch.optim.AdamW(b.parameters(), lr=1e-2, weight_decay=0.01, fused=True)
    for _ in range(5):
        x = torch.randn(16, 4)
        for net in (a, b):
            net.zero_grad()
            net(x).square().sum().backward()
        opt_a.step()
        adamw_step(opt_b)
    for p, q in zip(a.parameters(), b.parameters()):
        assert torch.equal(p, q)
    assert opt_a.state_dict()["state"][0]["step"] == opt_b.state_dict()["state"][0]["step"] == 5


def _batch(rng, world, n=64):
    return {
        "state": rng.integers(0, world.n_poses, n).astype(np.int32),
        "action": rng.integers(0, 3, n).astype(np.int8),
        "reward": -np.ones(n, np.float32),
        "next_state": rng.integers(0, world.n_poses, n).astype(np.int32),
        "goal": rng.integers(0, world.n_goals, n).astype(np.int32),
        "done": rng.random(n) < 0.2,
    }


def test_ddqn_step_equals_the_autograd_double_dqn_step():
    world = World(resolve_layout("Empty-10x10"))
    agent = GoalDDQN(world, DDQNConfig(hidden=(32, 32)), np.random.default_rng(0))
    q, q_target = copy.deepcopy(agent.q), copy.deepcopy(agent.q_target)
    batch = _batch(np.random.default_rng(1), world)

    target = agent.td_target(batch)  # Double DQN: online argmax, target value
    x = agent.encoder.inputs(batch["state"], batch["goal"])
    action = torch.from_numpy(batch["action"].astype(np.int64)).unsqueeze(1)
    loss = nn.functional.mse_loss(q(x).gather(1, action).squeeze(1), target)
    loss.backward()

    kernel_loss, _ = agent.steps.gradient_step(batch)
    torch.testing.assert_close(kernel_loss, loss.detach())
    assert_close(grads(agent.q), grads(q))
    # the soft target update follows the optimiser step
    for p_t, p_t0, p in zip(agent.q_target.parameters(), q_target.parameters(), agent.q.parameters()):
        torch.testing.assert_close(p_t, p_t0 + agent.cfg.tau * (p.detach() - p_t0))


def _expectile_loss(q: torch.Tensor, target: torch.Tensor, expectile: float) -> torch.Tensor:
    """The critics' loss, written as in IQL: |expectile - 1(target < q)| (target - q)^2, doubled
    so that 0.5 is the mean squared error, and twice that as the original sums two critics."""
    u = target - q
    return 2 * (2 * (expectile - (u < 0).float()).abs() * u.square()).mean()


def _squashed_sample(actor, x: torch.Tensor, noise: torch.Tensor):
    h = torch.relu(actor.trunk(x))
    mu, log_std = actor.mu(h), actor.log_std(h).clamp(LOG_STD_MIN, LOG_STD_MAX)
    std = log_std.exp()
    z = mu + std * noise
    a = torch.tanh(z)
    log_prob = (-0.5 * ((z - mu) / std) ** 2 - log_std - 0.5 * math.log(2 * math.pi)).sum(1)
    return a, log_prob - torch.log(1 - a.pow(2) + 1e-6).sum(1)


def _autograd_sac_step(sac: GoalSAC, batch, noise: torch.Tensor):
    """The SAC-v1 step of the original code through autograd, on a copy: twin critics on the
    Monte-Carlo return and their optimiser step; then V on min Q - alpha log pi and the actor on
    alpha log pi - min Q (critics held). Returns the gradients of critics, actor and V."""
    ref = GoalSAC(sac.world, sac.cfg, np.random.default_rng(0))
    ref.load_state_dict(sac.state_dict())
    cfg, actor, critics, v = ref.cfg, ref.actor, ref.critics, ref.v
    sg = ref.encoder.inputs(batch["state"], batch["goal"])
    action = ref.action_table[torch.from_numpy(batch["action"].astype(np.int64))]
    q = critics(torch.cat([sg, action], 1)).squeeze(2)
    target = torch.from_numpy(batch["reward"])
    if cfg.expectile == 0.5:
        (2 * nn.functional.mse_loss(q, target.expand_as(q))).backward()
    else:
        _expectile_loss(q, target.expand_as(q), cfg.expectile).backward()
    ref.optimizers["critics"].step()
    critic_grads = grads(critics)

    critics.requires_grad_(False)
    a, log_prob = _squashed_sample(actor, sg, noise)
    u = (a + 1) / 2  # the box point scaled to [0, 1], or its hat weights (networks.hat_features)
    if cfg.encoding == "grid":
        u = torch.clamp(1 - ((u * ref.box)[:, ref._axis_of] - ref._centres).abs(), min=0)
    q_pi = critics(torch.cat([sg, u], 1)).squeeze(2).min(dim=0).values
    nn.functional.mse_loss(v(sg).squeeze(1), (q_pi - cfg.alpha * log_prob).detach()).backward()
    (cfg.alpha * log_prob - q_pi).mean().backward()
    return critic_grads, grads(actor), grads(v)


@pytest.mark.parametrize(
    "expectile,encoding,goal_mode",
    [(0.5, "onehot", "position"), (0.9, "onehot", "position"), (0.5, "grid", "position"), (0.5, "grid", "pose")],
)
def test_sac_step_equals_the_autograd_sac_step(expectile, encoding, goal_mode):
    world = World(resolve_layout("FourRooms-10x10"), goal_mode)
    cfg = SACConfig(hidden=(32, 32, 32), expectile=expectile, encoding=encoding)
    sac = GoalSAC(world, cfg, np.random.default_rng(0))
    rng = np.random.default_rng(2)
    batch = _batch(rng, world)
    batch["action"] = sac.grid_ids(rng.integers(0, world.n_goals, 64)).astype(np.int32)
    batch["reward"] = -rng.integers(1, 6, 64).astype(np.float32)
    batch["done"][:] = True  # Monte-Carlo tuples

    torch.manual_seed(3)
    noise = torch.randn(64, sac.n_act)
    expected_critics, expected_actor, expected_v = _autograd_sac_step(sac, batch, noise)
    torch.manual_seed(3)  # the kernel's actor draws the same noise
    sac._gradient_step(batch, update_policy=True)
    assert_close(grads(sac.critics), expected_critics)
    assert_close(grads(sac.v), expected_v)
    assert_close(grads(sac.actor), expected_actor)


def test_continuous_sac_step_equals_the_autograd_sac_step():
    """Haarnoja et al.'s step through autograd, on a copy of the continuous learner: critics on the
    soft target, their Adam step, then the actor (critics held) and the temperature."""
    from subgoal.learners.continuous_sac import ContinuousSACConfig
    from subgoal.learners.continuous_sac import GoalSAC as ContinuousSAC

    n, n_in, n_act = 64, 6, 2
    sac = ContinuousSAC(n_in, n_act, ContinuousSACConfig(hidden=(32, 32)), np.random.default_rng(0))
    rng = np.random.default_rng(1)
    batch = {
        "x": rng.standard_normal((n, n_in)).astype(np.float32),
        "action": rng.uniform(-1, 1, (n, n_act)).astype(np.float32),
        "reward": -rng.integers(0, 2, n).astype(np.float32),
        "next_x": rng.standard_normal((n, n_in)).astype(np.float32),
        "done": rng.random(n) < 0.2,
    }
    ref = ContinuousSAC(n_in, n_act, sac.cfg, np.random.default_rng(0))
    ref.load_state_dict(sac.state_dict())
    torch.manual_seed(3)
    noise_next, noise = torch.randn(n, n_act), torch.randn(n, n_act)  # the order the kernel step draws them
    x, next_x = torch.from_numpy(batch["x"]), torch.from_numpy(batch["next_x"])
    alpha = ref.log_alpha.exp().detach()
    with torch.no_grad():
        a_next, logp_next = _squashed_sample(ref.actor, next_x, noise_next)
        q_next = ref.targets(torch.cat([next_x, a_next], 1)).min(dim=0).values.squeeze(-1)
        not_done = 1.0 - torch.from_numpy(batch["done"].astype(np.float32))
        target = torch.from_numpy(batch["reward"]) + ref.cfg.gamma * not_done * (q_next - alpha * logp_next)
    q = ref.critics(torch.cat([x, torch.from_numpy(batch["action"])], 1)).squeeze(-1)
    (nn.functional.mse_loss(q[0], target) + nn.functional.mse_loss(q[1], target)).backward()
    ref.critic_opt.step()
    expected_critics = grads(ref.critics)
    ref.critics.requires_grad_(False)
    a, logp = _squashed_sample(ref.actor, x, noise)
    q_pi = ref.critics(torch.cat([x, a], 1)).min(dim=0).values.squeeze(-1)
    (alpha * logp - q_pi).mean().backward()
    (-(ref.log_alpha * (logp.detach() + ref.target_entropy)).mean()).backward()

    torch.manual_seed(3)
    sac._gradient_step(batch)
    assert_close(grads(sac.critics), expected_critics)
    assert_close(grads(sac.actor), grads(ref.actor))
    torch.testing.assert_close(sac.log_alpha.grad, ref.log_alpha.grad, atol=ATOL, rtol=1e-4)


def test_the_learners_run_on_the_device_they_are_given_and_refuse_one_the_machine_lacks():
    from subgoal.algorithms import build_algorithm
    from subgoal.errors import UsageError
    from subgoal.experiments.setup import resolve_config

    cfg = resolve_config(
        "rcvl", env="FourRooms-10x10", overrides={"agent": {"low": {"device": "cpu"}, "high": {"device": "cpu"}}}
    )
    algo = build_algorithm("rcvl", World(resolve_layout("FourRooms-10x10")), cfg.agent, 0)
    for episode in range(3):  # acting, relabelling and both learners' steps through the device path
        algo.train_episode(episode)
    low, high = algo.learners.low, algo.learners.high
    assert low.gradient_steps > 0 and high.gradient_steps > 0
    assert {p.device.type for p in (*low.q.parameters(), *high.critics.parameters())} == {"cpu"}

    missing = next(d for d in ("cuda", "mps", "xpu") if not getattr(torch, d).is_available())
    for device, message in ((missing, f"no {missing} device"), ("toaster", "must name a torch device")):
        with pytest.raises(UsageError, match=message):
            resolve_config("rcvl", overrides={"agent": {"low": {"device": device}}})


@pytest.mark.parametrize("goal_mode", ["pose", "position"])
def test_the_actors_numpy_proposals_are_the_torch_actors(goal_mode):
    """``GoalSAC.propose`` runs the actor on a numpy copy; the torch module, with the same draw from
    torch's generator, proposes the same subgoals (sampled, greedy and with LRGP's noise), also after
    a gradient step has changed the weights."""
    world = World(resolve_layout("FourRooms-15x15"), goal_mode=goal_mode)
    sac = GoalSAC(world, SACConfig(hidden=(32, 32)), np.random.default_rng(0))
    rng = np.random.default_rng(1)

    def torch_proposal(state, goal, deterministic, noise):
        with torch.no_grad():
            a, _ = sac.actor(sac.encoder.inputs([state], [goal]), deterministic=deterministic)
        coords = np.floor(((a[0] + 1) / 2 * sac.box).numpy()) + (0 if noise is None else noise)
        coords = np.clip(coords, 0, sac._dims - 1).astype(np.int64)
        grid = int(np.ravel_multi_index(tuple(coords[::-1]), sac._dims[::-1]))
        cell = int(world.cell_id[coords[1], coords[0]])
        if cell < 0:
            return -1, grid
        return (cell * N_DIRS + int(coords[2]) if goal_mode == "pose" else cell), grid

    def proposals_agree(n=400):
        for i in range(n):
            state, goal = int(rng.integers(world.n_poses)), int(rng.integers(world.n_goals))
            deterministic = bool(i % 2)
            noise = rng.integers(-1, 2, size=sac.n_act) if i % 3 == 0 else None
            torch.manual_seed(i)
            expected = torch_proposal(state, goal, deterministic, noise)
            torch.manual_seed(i)
            assert sac.propose(state, goal, deterministic, noise) == expected

    proposals_agree()
    poses = rng.integers(world.n_poses, size=64)
    goals = rng.integers(world.n_goals, size=64)
    actions = sac.grid_ids(goals)
    sac.store(poses, actions, np.full(64, -1.0, np.float32), poses, goals, np.zeros(64, bool))
    sac.cfg.batch_size = 16
    sac.update(3)
    proposals_agree()
