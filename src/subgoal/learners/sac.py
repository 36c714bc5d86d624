"""The high level: goal-conditioned SAC over subgoal poses (thesis §2.6.3.1, §4.3.3, Table A.4).

The SAC-v1 form of the original code: a Gaussian actor squashed by tanh and
scaled onto the grid, twin critics Q(s, g, a) and a state value V(s, g) with a
soft-updated target. All optimisers are AdamW (the original used plain Adam for
its second critic, a slip). With the Monte-Carlo data of the hierarchies every
high-level tuple is terminal, so the critics regress the observed number of low
runs; V and the entropy term shape only the actor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import torch
from torch import nn

from subgoal.learners.kernels import MLPKernel, adamw_step, with_gradients
from subgoal.learners.networks import (
    Encoder,
    EncodingName,
    EnsembleMLP,
    mlp,
    numpy_forward,
    numpy_layers,
    on_device,
    pose_features,
    validate_learner,
)
from subgoal.learners.replay import ReplayBuffer
from subgoal.worlds.core import N_DIRS, World

LOG_STD_MIN, LOG_STD_MAX = -20.0, 2.0


@dataclass
class SACConfig:
    """High-level SAC. Defaults: thesis Table A.4.

    Attributes:
        hidden: Widths of every network (Table A.4: (128,)*4).
        encoding: State/goal input encoding, as the low level's; ``"grid"`` encodes the critics'
            subgoal input the same way (hat weights per column, row and direction), where the
            others give it as box coordinates scaled to [0, 1].
        lr: AdamW learning rate of actor, critics and value (3e-4).
        weight_decay: AdamW weight decay (torch default 0.01).
        alpha: Entropy weight, fixed (Table A.4: 1).
        gamma: Discount (1).
        tau: Soft update of the target value network (0.005).
        buffer_size: Replay capacity (1e6).
        batch_size: Minibatch (256).
        updates_per_episode: Critic gradient steps after every episode (the original code: 5; the
            thesis gives no number).
        device: Where the networks live and learn (``cpu``, ``cuda``, ...).
        policy_every: Actor and value gradient steps happen on every ``policy_every``-th critic
            step (1: every step, SAC as the thesis). RCVL uses the actor only when a vicinity is
            empty, so it may update it less often; see docs/fidelity.md.
        expectile: The critics' regression: 0.5 is the mean squared error (the thesis); above
            0.5 an error where Q lies below its target weighs ``expectile`` and one above it
            ``1 - expectile`` (expectile regression, as IQL's value loss), so Q leans toward the
            better of the returns it sees. Monte-Carlo returns are those the behaviour achieved,
            exploration included; in a deterministic world the best of them is achievable.
    """

    hidden: tuple[int, ...] = (128, 128, 128, 128)
    encoding: EncodingName = "onehot"
    lr: float = 3e-4
    weight_decay: float = 0.01
    alpha: float = 1.0
    gamma: float = 1.0
    tau: float = 0.005
    buffer_size: int = 1_000_000
    batch_size: int = 256
    updates_per_episode: int = 5
    policy_every: int = 1
    expectile: float = field(default=0.5, metadata={"experimental": True})  # measured, not adopted
    device: str = "cpu"

    def validate(self, prefix: str = "high.") -> None:
        validate_learner(self, prefix)
        if self.alpha < 0:
            raise ValueError(f"{prefix}alpha must be >= 0, got {self.alpha}")
        if self.policy_every <= 0:
            raise ValueError(f"{prefix}policy_every must be positive, got {self.policy_every}")
        if not 0 < self.expectile < 1:
            raise ValueError(f"{prefix}expectile must lie in (0, 1), got {self.expectile}")


HIGH_FIELDS = {
    "state": np.int32,
    "action": np.int32,
    "reward": np.float32,
    "next_state": np.int32,
    "goal": np.int32,
    "done": np.bool_,
}


class Actor(nn.Module):
    """Gaussian policy over the continuous subgoal box, tanh-squashed."""

    def __init__(self, n_in: int, hidden: tuple[int, ...], n_act: int):
        super().__init__()
        self.trunk = mlp(n_in, hidden[:-1], hidden[-1]) if len(hidden) > 1 else nn.Linear(n_in, hidden[0])
        self.mu = nn.Linear(hidden[-1], n_act)
        self.log_std = nn.Linear(hidden[-1], n_act)

    def forward(self, x: torch.Tensor, deterministic: bool = False):
        h = torch.relu(self.trunk(x))
        mu = self.mu(h)
        if deterministic:
            return torch.tanh(mu), None
        log_std = self.log_std(h).clamp(LOG_STD_MIN, LOG_STD_MAX)
        std = log_std.exp()
        z = mu + std * torch.randn_like(mu)
        a = torch.tanh(z)
        log_prob = (-0.5 * ((z - mu) / std) ** 2 - log_std - 0.5 * math.log(2 * math.pi)).sum(1)
        log_prob = log_prob - torch.log(1 - a.pow(2) + 1e-6).sum(1)
        return a, log_prob


class ActorKernel:
    """The actor's reparameterised sample and its log-probability (``Actor.forward``), forward and
    backward by hand (kernels.py), for the policy step.

    Under the reparameterisation z = mu + std * eps the Gaussian's quadratic term is -eps^2 / 2, a
    constant of the parameters, so only -log std and the tanh correction carry gradient. The mean
    and log-std heads run as one product each way, their weights side by side (as acting has them).
    """

    def __init__(self, actor: Actor):
        self.trunk = MLPKernel.of(actor.trunk)
        self.mu, self.log_std = actor.mu, actor.log_std
        self.n_act = actor.mu.out_features
        with_gradients((*self.mu.parameters(), *self.log_std.parameters()))

    @torch.no_grad()
    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        h = self.trunk.forward(x)[0].relu_()  # the trunk's own output buffer: its backward reads only inputs
        w = torch.cat([self.mu.weight, self.log_std.weight])
        out = torch.addmm(torch.cat([self.mu.bias, self.log_std.bias]), h, w.t())
        mu, raw = out[:, : self.n_act], out[:, self.n_act :]
        log_std = raw.clamp(LOG_STD_MIN, LOG_STD_MAX)
        std = log_std.exp()
        eps = torch.randn_like(mu)
        a = torch.tanh(mu + std * eps)
        log_prob = (-0.5 * eps.square() - log_std - 0.5 * math.log(2 * math.pi)).sum(1)
        log_prob = log_prob - torch.log(1 - a.square() + 1e-6).sum(1)
        self._saved = h, w, raw, std, eps, a
        return a, log_prob

    @torch.no_grad()
    def backward(self, d_a: torch.Tensor, d_log_prob: torch.Tensor) -> None:
        """Writes the actor's gradients of a loss with these gradients at ``a`` and ``log_prob``."""
        h, w, raw, std, eps, a = self._saved
        n = self.n_act
        d_lp = d_log_prob.unsqueeze(1)
        one_minus_a2 = 1 - a.square()
        d_a = d_a + d_lp * 2 * a / (one_minus_a2 + 1e-6)  # the tanh correction -log(1 - a^2 + 1e-6)
        d_z = d_a * one_minus_a2
        d_log_std = d_z * eps * std - d_lp
        d_raw = d_log_std * ((raw >= LOG_STD_MIN) & (raw <= LOG_STD_MAX))
        d_out = torch.cat([d_z, d_raw], 1)
        d_w, d_b = d_out.t() @ h, d_out.sum(0)
        self.mu.weight.grad.copy_(d_w[:n])
        self.log_std.weight.grad.copy_(d_w[n:])
        self.mu.bias.grad.copy_(d_b[:n])
        self.log_std.bias.grad.copy_(d_b[n:])
        d_h = d_out @ w
        torch.ops.aten.threshold_backward.grad_input(d_h, h, 0.0, grad_input=d_h)
        self.trunk.backward(d_h.unsqueeze(0))


class GoalSAC:
    """SAC proposing subgoal poses (or cells) for (state, goal) pairs.

    Actions live in the box [0, W) x [0, H) [x [0, 4)]; a proposal is the box
    point floored onto the grid. The critics see an action as box coordinates
    scaled to [0, 1], or with the ``grid`` encoding as hat weights over the columns,
    rows and directions (``networks.hat_features``); a stored (integer) subgoal sits
    at its cell's centre.

    Args:
        world: Sizes and encodings; ``world.goal_mode`` sets the subgoal space.
        cfg: Hyper-parameters.
        rng: Replay sampling.
    """

    def __init__(self, world: World, cfg: SACConfig, rng: np.random.Generator):
        cfg.validate()
        self.cfg, self.world, self.rng = cfg, world, rng
        self.encoder = Encoder(world, cfg.encoding, cfg.device)
        device = self.encoder.device
        pose_mode = world.goal_mode == "pose"
        self.box = torch.tensor(
            [world.layout.width, world.layout.height] + ([N_DIRS] if pose_mode else []), dtype=torch.float32
        )
        self.n_act = len(self.box)
        self._grid = cfg.encoding == "grid"
        self._dims = self.box.numpy().astype(np.int64)
        # With hat weights: one input per column, row (and direction), its axis and its centre.
        self._axis_of = torch.from_numpy(np.repeat(np.arange(self.n_act), self._dims)).to(device)
        centres = np.concatenate([np.arange(n) + 0.5 for n in self._dims]).astype(np.float32)
        self._centres = torch.from_numpy(centres).to(device)
        self.action_dim = int(self._dims.sum()) if self._grid else self.n_act
        sg_in = self.encoder.pose_dim + self.encoder.goal_dim
        hidden = tuple(cfg.hidden)
        self.actor = Actor(sg_in, hidden, self.n_act).to(device)
        self.critics = EnsembleMLP(2, sg_in + self.action_dim, hidden, 1).to(device)  # Q1 and Q2
        self.v = mlp(sg_in, hidden, 1).to(device)
        self.v_target = mlp(sg_in, hidden, 1).to(device)
        self.v_target.load_state_dict(self.v.state_dict())
        self.v_target.requires_grad_(False)

        def adamw(module):
            return torch.optim.AdamW(module.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay, fused=True)

        self.optimizers = {"actor": adamw(self.actor), "critics": adamw(self.critics), "v": adamw(self.v)}
        # Every gradient step runs by hand (kernels.py): same maths as autograd, a fraction of its overhead.
        self._critics_kernel, self._v_kernel = MLPKernel.of(self.critics), MLPKernel.of(self.v)
        self._actor_kernel = ActorKernel(self.actor)
        self.buffer = ReplayBuffer(cfg.buffer_size, HIGH_FIELDS)
        # Actions are stored as grid ids over the whole box, walls included, so that a
        # proposal onto a wall can be penalised like any other. The critics see the box
        # coordinates of the cell centre, scaled to [0, 1], or the cell's hat weights.
        grid = np.stack(np.unravel_index(np.arange(int(np.prod(self._dims))), self._dims[::-1]), axis=1)[:, ::-1]
        if self._grid:
            self._action_np = pose_features(grid, world, "grid")
        else:
            self._action_np = (grid.astype(np.float32) + 0.5) / self.box.numpy()
        self.action_table = torch.from_numpy(self._action_np).to(device)
        self._box = self.box.to(device)
        self._v_params, self._vt_params = list(self.v.parameters()), list(self.v_target.parameters())
        self._pose_np, self._goal_np = self.encoder.pose_np, self.encoder.goal_np
        self._numpy_critics: list[tuple[np.ndarray, np.ndarray]] = []
        self._numpy_actor: list[tuple[np.ndarray, np.ndarray]] = []
        self._box_np = self.box.numpy()
        self._dims_list = self._dims.tolist()
        self._numpy_key: int | None = None
        self.gradient_steps = 0

    # --- acting -----------------------------------------------------------------------
    def grid_ids(self, goals) -> np.ndarray:
        """Subgoal (goal) ids -> grid action ids."""
        coords = self.world.goal_xy(np.asarray(goals, dtype=np.int64))
        return np.ravel_multi_index(tuple(coords[:, ::-1].T), self._dims[::-1])

    def propose(self, state: int, goal: int, deterministic: bool, noise: np.ndarray | None = None):
        """One subgoal from the actor: ``(subgoal id, or -1 on a wall cell; grid action id)``:
        ``proposal_of`` the actor's output for the pair."""
        return self.proposal_of(self.actor_out(state, goal), deterministic, noise)

    def actor_out(self, states, goals) -> np.ndarray:
        """The actor's mean and raw log-std side by side, for state and goal ids (scalars: one row).

        It runs ``Actor.forward`` on a numpy copy of the actor: a failing LRGP episode proposes hundreds
        of times, and a torch call for one row cost most of its greedy tests' time."""
        self._refresh_numpy()
        x = np.concatenate([self._pose_np[np.atleast_1d(states)], self._goal_np[np.atleast_1d(goals)]], axis=1)
        out = numpy_forward(self._numpy_actor, x)
        return out[0] if np.ndim(states) == 0 else out

    def proposal_of(self, out: np.ndarray, deterministic: bool, noise: np.ndarray | None = None) -> tuple[int, int]:
        """The subgoal of one row of ``actor_out``: the squashed box point (its mean, or a sample
        whose noise is drawn from torch's CPU generator, as ``Actor.forward`` draws it on the CPU)
        floored and clipped onto the grid. ``noise`` (integer offsets per coordinate) perturbs it
        first, as LRGP's re-proposal after a refused subgoal."""
        mu, log_std = np.split(out, 2)
        if deterministic:
            a = np.tanh(mu)
        else:
            std = np.exp(np.clip(log_std, LOG_STD_MIN, LOG_STD_MAX))
            a = np.tanh(mu + std * torch.randn(1, self.n_act).numpy()[0])
        coords = np.floor((a + 1) / 2 * self._box_np)
        if noise is not None:
            coords = coords + noise
        # on Python ints from here: numpy's calls on a 2- or 3-vector cost more than the arithmetic
        coords = [min(max(int(v), 0), n - 1) for v, n in zip(coords.tolist(), self._dims_list)]
        grid = 0
        for v, n in zip(reversed(coords), reversed(self._dims_list)):  # np.ravel_multi_index of coords[::-1]
            grid = grid * n + v
        cell = int(self.world.cell_id[coords[1], coords[0]])
        if cell < 0:
            return -1, grid
        return (cell * N_DIRS + coords[2] if self.world.goal_mode == "pose" else cell), grid

    def q_values(self, states, subgoals, goals, which: str = "min") -> np.ndarray:
        """Q(s, subgoal, g) for arrays of state, subgoal and goal ids, one batched evaluation.

        ``which``: ``"min"`` of the twin critics, ``"q1"``, or ``"mean"``. RCVL scores a
        vicinity with this at every proposal, so it runs on a numpy copy of the critics
        (refreshed after every gradient step): a few dozen candidates cost microseconds
        instead of torch's per-call overhead.
        """
        self._refresh_numpy()
        states, goals = np.asarray(states, dtype=np.int64), np.asarray(goals, dtype=np.int64)
        x = np.concatenate(
            [self._pose_np[states], self._goal_np[goals], self._action_np[self.grid_ids(subgoals)]], axis=1
        )
        q1, q2 = numpy_forward(self._numpy_critics, x[None])[..., 0]  # both critics: batched over axis 0
        if which == "q1":
            return q1
        return np.minimum(q1, q2) if which == "min" else (q1 + q2) / 2

    def _refresh_numpy(self) -> None:
        """The numpy copies of the critics and the actor (its heads side by side), made anew after
        every gradient step."""
        if self._numpy_key == self.gradient_steps:
            return

        def copy(t: torch.Tensor) -> np.ndarray:
            return t.detach().cpu().numpy().copy()

        self._numpy_critics = [(copy(w), copy(b)) for w, b in zip(self.critics.weights, self.critics.biases)]
        [(mu_w, mu_b)], [(log_std_w, log_std_b)] = numpy_layers(self.actor.mu), numpy_layers(self.actor.log_std)
        heads = (np.concatenate([mu_w, log_std_w], axis=1), np.concatenate([mu_b, log_std_b]))
        self._numpy_actor = [*numpy_layers(self.actor.trunk), heads]
        self._numpy_key = self.gradient_steps

    @torch.no_grad()
    def state_value(self, states, goals) -> np.ndarray:
        return self.v(self.encoder.inputs(states, goals)).squeeze(1).cpu().numpy()

    # --- learning ----------------------------------------------------------------------
    def store(self, state, action, reward, next_state, goal, done) -> None:
        self.buffer.add(state=state, action=action, reward=reward, next_state=next_state, goal=goal, done=done)

    def update(self, n_steps: int | None = None) -> float:
        n_steps = self.cfg.updates_per_episode if n_steps is None else n_steps
        if len(self.buffer) == 0 or n_steps == 0:
            return float("nan")
        losses = []
        for _ in range(n_steps):
            policy = self.gradient_steps % self.cfg.policy_every == 0
            losses.append(self._gradient_step(self.buffer.sample(self.rng, self.cfg.batch_size), policy))
        return float(torch.stack(losses).mean())

    def _gradient_step(self, batch: dict[str, np.ndarray], update_policy: bool = True) -> torch.Tensor:
        cfg = self.cfg
        sg = self.encoder.inputs(batch["state"], batch["goal"])
        device = self.encoder.device
        action = self.action_table[on_device(batch["action"].astype(np.int64), device)]
        reward = on_device(batch["reward"], device)
        not_done = on_device(~batch["done"], device).float()
        with torch.no_grad():
            q_target = reward
            if not_done.any():  # Monte-Carlo tuples are all terminal: their target is the return
                q_target = reward + cfg.gamma * not_done * self.v_target(
                    self.encoder.inputs(batch["next_state"], batch["goal"])
                ).squeeze(1)
        sa = torch.cat([sg, action], 1)
        q = self._critics_kernel.forward(sa)  # (2, batch, 1): both critics regress the same target
        error = q - q_target.view(1, -1, 1)
        weighted = error  # d/dq of the loss's per-sample term, halved: the error itself for the mse
        if cfg.expectile != 0.5:  # twice the expectile weight, which is 1 on both sides at 0.5
            weighted = error * torch.where(error < 0, 2 * cfg.expectile, 2 * (1 - cfg.expectile))
        q_loss = 2 * (weighted * error).mean()
        self._critics_kernel.backward(weighted * (4.0 / error.numel()))  # d q_loss / dq
        adamw_step(self.optimizers["critics"])
        if update_policy:
            self._policy_step(sg)
        self.gradient_steps += 1
        return q_loss

    @torch.no_grad()
    def _policy_step(self, sg: torch.Tensor) -> None:
        """V regresses min Q - alpha log pi of a fresh sample; the actor descends
        alpha log pi - min Q (the twin critics fixed), then the target V follows."""
        cfg = self.cfg
        a, log_prob = self._actor_kernel.forward(sg)
        features, offsets = self._actor_action_features(a)
        sa_pi = torch.cat([sg, features], 1)
        q = self._critics_kernel.forward(sa_pi)[:, :, 0]
        q_pi, lower = q.min(dim=0)
        v_error = self._v_kernel.forward(sg)[0, :, 0] - (q_pi - cfg.alpha * log_prob)
        self._v_kernel.backward((v_error * (2.0 / len(v_error))).view(1, -1, 1))  # d mse / dV
        adamw_step(self.optimizers["v"])

        n = len(q_pi)  # actor loss: mean(alpha log pi - min Q)
        d_q = torch.zeros_like(q).scatter_(0, lower.unsqueeze(0), -1.0 / n).unsqueeze(2)
        d_sa = self._critics_kernel.backward(d_q, weight_grads=False, input_grad=True)
        d_a = self._action_gradient(d_sa[:, -self.action_dim :], offsets)
        self._actor_kernel.backward(d_a, torch.full_like(log_prob, cfg.alpha / n))
        adamw_step(self.optimizers["actor"])
        torch._foreach_lerp_(self._vt_params, self._v_params, cfg.tau)

    def _actor_action_features(self, a: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor | None]:
        """The critics' input for the actor's actions in [-1, 1]: the box point scaled to [0, 1],
        or its hat weights; with them, each weight's offset from its cell centre (for the gradient)."""
        if not self._grid:
            return (a + 1) / 2, None
        offsets = ((a + 1) / 2 * self._box)[:, self._axis_of] - self._centres
        return (1 - offsets.abs()).clamp_(min=0), offsets

    def _action_gradient(self, d_features: torch.Tensor, offsets: torch.Tensor | None) -> torch.Tensor:
        """d loss / d a from d loss / d (the critics' action input)."""
        if offsets is None:
            return d_features / 2
        d_u = -(d_features * offsets.sign() * (offsets.abs() < 1))  # a hat's slope is -sign(offset) inside it
        per_axis = torch.zeros(len(d_u), self.n_act, dtype=d_u.dtype, device=d_u.device)
        return per_axis.index_add_(1, self._axis_of, d_u) * (self._box / 2)

    # --- checkpointing ------------------------------------------------------------------
    def state_dict(self) -> dict:
        nets = {n: getattr(self, n).state_dict() for n in ("actor", "critics", "v", "v_target")}
        return {
            "nets": nets,
            "optimizers": {k: o.state_dict() for k, o in self.optimizers.items()},
            "buffer": self.buffer.state_dict(),
            "gradient_steps": self.gradient_steps,
        }

    def load_state_dict(self, state: dict) -> None:
        for name, sd in state["nets"].items():
            getattr(self, name).load_state_dict(sd)
        for name, sd in state["optimizers"].items():
            self.optimizers[name].load_state_dict(sd)
        self.buffer.load_state_dict(state["buffer"])
        self.gradient_steps = int(state["gradient_steps"])
        self._numpy_key = None  # new weights: the numpy copy is stale
