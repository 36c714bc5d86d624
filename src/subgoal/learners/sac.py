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
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from subgoal.learners.networks import Encoder, EncodingName, EnsembleMLP, mlp, numpy_forward, validate_learner
from subgoal.learners.replay import ReplayBuffer
from subgoal.worlds.core import N_DIRS, World

LOG_STD_MIN, LOG_STD_MAX = -20.0, 2.0


@dataclass
class SACConfig:
    """High-level SAC. Defaults: thesis Table A.4.

    Attributes:
        hidden: Widths of every network (Table A.4: (128,)*4).
        encoding: State/goal input encoding, as the low level's.
        lr: AdamW learning rate of actor, critics and value (3e-4).
        weight_decay: AdamW weight decay (torch default 0.01).
        alpha: Entropy weight, fixed (Table A.4: 1).
        gamma: Discount (1).
        tau: Soft update of the target value network (0.005).
        buffer_size: Replay capacity (1e6).
        batch_size: Minibatch (256).
        updates_per_episode: Critic gradient steps after every episode (5).
        policy_every: Actor and value gradient steps happen on every ``policy_every``-th critic
            step (1: every step, SAC as the thesis). RCVL uses the actor only when a vicinity is
            empty, so it may update it less often; see docs/fidelity.md.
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

    def validate(self, prefix: str = "high.") -> None:
        validate_learner(self, prefix)
        if self.alpha < 0:
            raise ValueError(f"{prefix}alpha must be >= 0, got {self.alpha}")
        if self.policy_every <= 0:
            raise ValueError(f"{prefix}policy_every must be positive, got {self.policy_every}")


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


class GoalSAC:
    """SAC proposing subgoal poses (or cells) for (state, goal) pairs.

    Actions live in the box [0, W) x [0, H) [x [0, 4)]; a proposal is the box
    point floored onto the grid. The critics see an action as box coordinates
    scaled to [0, 1]; a stored (integer) subgoal sits at its cell's centre.

    Args:
        world: Sizes and encodings; ``world.goal_mode`` sets the subgoal space.
        cfg: Hyper-parameters.
        rng: Replay sampling.
    """

    def __init__(self, world: World, cfg: SACConfig, rng: np.random.Generator):
        cfg.validate()
        self.cfg, self.world, self.rng = cfg, world, rng
        self.encoder = Encoder(world, cfg.encoding)
        pose_mode = world.goal_mode == "pose"
        self.box = torch.tensor(
            [world.layout.width, world.layout.height] + ([N_DIRS] if pose_mode else []), dtype=torch.float32
        )
        self.n_act = len(self.box)
        sg_in = self.encoder.pose_dim + self.encoder.goal_dim
        hidden = tuple(cfg.hidden)
        self.actor = Actor(sg_in, hidden, self.n_act)
        self.critics = EnsembleMLP(2, sg_in + self.n_act, hidden, 1)  # Q1 and Q2
        self.v = mlp(sg_in, hidden, 1)
        self.v_target = mlp(sg_in, hidden, 1)
        self.v_target.load_state_dict(self.v.state_dict())
        self.v_target.requires_grad_(False)

        def adamw(module):
            return torch.optim.AdamW(module.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay, fused=True)

        self.optimizers = {"actor": adamw(self.actor), "critics": adamw(self.critics), "v": adamw(self.v)}
        self.buffer = ReplayBuffer(cfg.buffer_size, HIGH_FIELDS)
        # Actions are stored as grid ids over the whole box, walls included, so that a
        # proposal onto a wall can be penalised like any other. The critics see the box
        # coordinates of the cell centre, scaled to [0, 1].
        self._dims = self.box.numpy().astype(np.int64)
        grid = np.stack(np.unravel_index(np.arange(int(np.prod(self._dims))), self._dims[::-1]), axis=1)[:, ::-1]
        self.action_table = torch.from_numpy(grid.astype(np.float32) + 0.5) / self.box
        self._v_params, self._vt_params = list(self.v.parameters()), list(self.v_target.parameters())
        self._pose_np, self._goal_np = self.encoder.pose_table.numpy(), self.encoder.goal_table.numpy()
        self._action_np = self.action_table.numpy()
        self._numpy_critics: list[tuple[np.ndarray, np.ndarray]] = []
        self._numpy_key: int | None = None
        self.gradient_steps = 0

    # --- acting -----------------------------------------------------------------------
    def grid_ids(self, goals) -> np.ndarray:
        """Subgoal (goal) ids -> grid action ids."""
        coords = self.world.goal_xy(np.asarray(goals, dtype=np.int64))
        return np.ravel_multi_index(tuple(coords[:, ::-1].T), self._dims[::-1])

    @torch.no_grad()
    def propose(self, state: int, goal: int, deterministic: bool, noise: np.ndarray | None = None):
        """One subgoal from the actor: ``(subgoal id, or -1 on a wall cell; grid action id)``.

        The squashed box point is floored and clipped onto the grid. ``noise``
        (integer offsets per coordinate) perturbs it first, as LRGP's re-proposal
        after a refused subgoal.
        """
        a, _ = self.actor(self.encoder.inputs([state], [goal]), deterministic=deterministic)
        coords = np.floor(((a[0] + 1) / 2 * self.box).numpy())
        if noise is not None:
            coords = coords + noise
        coords = np.clip(coords, 0, self._dims - 1).astype(np.int64)
        grid = int(np.ravel_multi_index(tuple(coords[::-1]), self._dims[::-1]))
        cell = int(self.world.cell_id[coords[1], coords[0]])
        if cell < 0:
            return -1, grid
        return (cell * N_DIRS + int(coords[2]) if self.world.goal_mode == "pose" else cell), grid

    def q_values(self, states, subgoals, goals, which: str = "min") -> np.ndarray:
        """Q(s, subgoal, g) for arrays of state, subgoal and goal ids, one batched evaluation.

        ``which``: ``"min"`` of the twin critics, ``"q1"``, or ``"mean"``. RCVL scores a
        vicinity with this at every proposal, so it runs on a numpy copy of the critics
        (refreshed after every gradient step): a few dozen candidates cost microseconds
        instead of torch's per-call overhead.
        """
        if self._numpy_key != self.gradient_steps:
            self._numpy_critics = [
                (w.detach().numpy().copy(), b.detach().numpy().copy())
                for w, b in zip(self.critics.weights, self.critics.biases)
            ]
            self._numpy_key = self.gradient_steps
        states, goals = np.asarray(states, dtype=np.int64), np.asarray(goals, dtype=np.int64)
        x = np.concatenate(
            [self._pose_np[states], self._goal_np[goals], self._action_np[self.grid_ids(subgoals)]], axis=1
        )
        q1, q2 = numpy_forward(self._numpy_critics, x[None])[..., 0]  # both critics: batched over axis 0
        if which == "q1":
            return q1
        return np.minimum(q1, q2) if which == "min" else (q1 + q2) / 2

    @torch.no_grad()
    def state_value(self, states, goals) -> np.ndarray:
        return self.v(self.encoder.inputs(states, goals)).squeeze(1).numpy()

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
        action = self.action_table[torch.from_numpy(batch["action"].astype(np.int64))]
        reward = torch.from_numpy(batch["reward"])
        not_done = torch.from_numpy(~batch["done"]).float()
        with torch.no_grad():
            q_target = reward
            if not_done.any():  # Monte-Carlo tuples are all terminal: their target is the return
                q_target = reward + cfg.gamma * not_done * self.v_target(
                    self.encoder.inputs(batch["next_state"], batch["goal"])
                ).squeeze(1)
        sa = torch.cat([sg, action], 1)
        q = self.critics(sa).squeeze(2)  # (2, batch): both critics regress the same target
        q_loss = 2 * nn.functional.mse_loss(q, q_target.expand_as(q))
        self.optimizers["critics"].zero_grad(set_to_none=True)
        q_loss.backward()
        self.optimizers["critics"].step()
        if update_policy:
            self._policy_step(sg)
        self.gradient_steps += 1
        return q_loss.detach()

    def _policy_step(self, sg: torch.Tensor) -> None:
        cfg = self.cfg
        self.critics.requires_grad_(False)  # the actor's loss needs no critic weight gradients
        a, log_prob = self.actor(sg)
        sa_pi = torch.cat([sg, (a + 1) / 2], 1)  # the box point, scaled to [0, 1]
        q_pi = self.critics(sa_pi).squeeze(2).min(dim=0).values
        with torch.no_grad():
            v_target = q_pi - cfg.alpha * log_prob
        v_loss = nn.functional.mse_loss(self.v(sg).squeeze(1), v_target)
        self.optimizers["v"].zero_grad(set_to_none=True)
        v_loss.backward()
        self.optimizers["v"].step()

        actor_loss = (cfg.alpha * log_prob - q_pi).mean()
        self.optimizers["actor"].zero_grad(set_to_none=True)
        actor_loss.backward()
        self.optimizers["actor"].step()
        self.critics.requires_grad_(True)
        with torch.no_grad():
            torch._foreach_lerp_(self._vt_params, self._v_params, cfg.tau)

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
