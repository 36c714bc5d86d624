"""Goal-conditioned SAC with continuous actions: the low level of continuous worlds.

Soft Actor-Critic as Haarnoja et al. give it in "Soft Actor-Critic Algorithms and Applications"
(2018): a tanh-squashed Gaussian actor, twin critics with Polyak-averaged targets, and the
temperature learned toward an entropy target of -dim(A). Chosen over TD3 because its stochastic
actor explores without a noise schedule to tune per world, and because it is the learner of the
external reference (Stable-Baselines3's SAC with HER) that the continuous results stand beside.

Inputs are the world's features of (observation, goal); rewards are 0 on reaching the goal and -1
otherwise, a success terminal. Acting runs on numpy copies of the actor (one episode's step costs
microseconds, not a torch call) with the caller's random stream; updates draw from the replay's
stream and torch's own generator, both in the checkpoint.

The networks are the high level's (``learners/sac.py``): an actor trunk with a mean and a log-std
head, the twin critics one two-member ``EnsembleMLP``; every gradient step runs on the hand-written
forward and backward passes of ``learners/kernels.py`` and Adam as AdamW's fused kernel with no
weight decay (the same update), checked against autograd by ``tests/test_kernels.py``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from subgoal.learners.her import HERConfig, future_indices
from subgoal.learners.kernels import MLPKernel, adamw_step
from subgoal.learners.networks import EnsembleMLP, check_widths_fit, numpy_forward
from subgoal.learners.replay import ReplayBuffer
from subgoal.learners.sac import LOG_STD_MAX, LOG_STD_MIN, Actor, ActorKernel


@dataclass
class ContinuousSACConfig:
    """Goal-conditioned SAC. Defaults: Haarnoja et al. (2018), Table 1, unless noted.

    Attributes:
        hidden: Widths of the actor and of each critic (Haarnoja et al.: (256, 256)).
        lr: Adam learning rate of actor, critics and temperature (Haarnoja et al.: 3e-4).
        gamma: Discount (Haarnoja et al.: 0.99).
        tau: Polyak rate of the target critics (Haarnoja et al.: 0.005).
        buffer_size: Replay capacity (Haarnoja et al.: 1e6).
        batch_size: Minibatch (Haarnoja et al.: 256).
        updates_per_step: Gradient steps per environment step, taken after each episode
            (Haarnoja et al.: 1).
        learning_starts: Ours: environment steps of uniform random actions before the first
            update (1,000; the replay then holds a spread of goals to learn from).
        init_alpha: Ours: the temperature's starting value (1).
        target_entropy_scale: The entropy target is this times -dim(A) (Haarnoja et al.: 1).
    """

    hidden: tuple[int, ...] = (256, 256)
    lr: float = 3e-4
    gamma: float = 0.99
    tau: float = 0.005
    buffer_size: int = 1_000_000
    batch_size: int = 256
    updates_per_step: float = 1.0
    learning_starts: int = 1000
    init_alpha: float = 1.0
    target_entropy_scale: float = 1.0

    def validate(self, prefix: str = "sac.") -> None:
        self.hidden = tuple(int(w) for w in self.hidden)
        check_widths_fit(self.hidden, f"{prefix}hidden")
        for name in ("lr", "tau", "init_alpha"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{prefix}{name} must be > 0, got {getattr(self, name)}")
        if not 0 < self.gamma <= 1:
            raise ValueError(f"{prefix}gamma must be in (0, 1], got {self.gamma}")
        if self.buffer_size < 1 or self.batch_size < 1:
            raise ValueError(f"{prefix}buffer_size and {prefix}batch_size must be >= 1")
        if self.updates_per_step < 0 or self.learning_starts < 0:
            raise ValueError(f"{prefix}updates_per_step and {prefix}learning_starts must be >= 0")


@dataclass
class UpdateStats:
    critic_loss: float = float("nan")
    actor_loss: float = float("nan")
    alpha: float = float("nan")
    q_mean: float = float("nan")


class GoalSAC:
    """SAC over (features of state and goal) -> action in [-1, 1]^d.

    Args:
        n_in: Length of the input features.
        n_actions: Dimension of the action.
        cfg: The configuration.
        replay_rng: The stream minibatches are drawn from.
    """

    def __init__(self, n_in: int, n_actions: int, cfg: ContinuousSACConfig, replay_rng: np.random.Generator):
        self.cfg, self.n_in, self.n_actions = cfg, n_in, n_actions
        self.rng = replay_rng
        self.actor = Actor(n_in, cfg.hidden, n_actions)
        self.critics = EnsembleMLP(2, n_in + n_actions, cfg.hidden, 1)  # Q1 and Q2
        self.targets = EnsembleMLP(2, n_in + n_actions, cfg.hidden, 1)
        self.targets.load_state_dict(self.critics.state_dict())
        self.targets.requires_grad_(False)
        self.log_alpha = torch.tensor(math.log(cfg.init_alpha), requires_grad=True)
        self.target_entropy = -cfg.target_entropy_scale * n_actions

        def adam(params):
            return torch.optim.AdamW(params, lr=cfg.lr, weight_decay=0.0, fused=True)

        self.actor_opt = adam(self.actor.parameters())
        self.critic_opt = adam(self.critics.parameters())
        self.alpha_opt = adam([self.log_alpha])
        self._actor_kernel = ActorKernel(self.actor)
        self._critic_kernel, self._target_kernel = MLPKernel.of(self.critics), MLPKernel.of(self.targets)
        self._critic_params, self._target_params = list(self.critics.parameters()), list(self.targets.parameters())
        self.buffer = ReplayBuffer(
            cfg.buffer_size,
            {
                "x": (np.float32, (n_in,)),
                "action": (np.float32, (n_actions,)),
                "reward": np.float32,
                "next_x": (np.float32, (n_in,)),
                "done": bool,
            },
        )
        self.gradient_steps = 0
        self._actor_layers: list[tuple[np.ndarray, np.ndarray]] | None = None

    # --- acting ------------------------------------------------------------------------
    def _layers(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """The actor as numpy layers: the trunk's, then both heads side by side as the last."""
        if self._actor_layers is None:
            trunk = [m for m in self.actor.trunk.modules() if isinstance(m, torch.nn.Linear)]
            heads = (self.actor.mu, self.actor.log_std)
            self._actor_layers = [(m.weight.detach().numpy().T.copy(), m.bias.detach().numpy().copy()) for m in trunk]
            self._actor_layers.append(
                (
                    np.concatenate([h.weight.detach().numpy().T for h in heads], axis=1),
                    np.concatenate([h.bias.detach().numpy() for h in heads]),
                )
            )
        return self._actor_layers

    def act(self, x: np.ndarray, rng: np.random.Generator | None = None) -> np.ndarray:
        """Actions for a batch of inputs: the squashed mean (greedy), or with ``rng`` a sample."""
        out = numpy_forward(self._layers(), np.asarray(x, dtype=np.float32))
        mean, log_std = out[..., : self.n_actions], out[..., self.n_actions :]
        if rng is None:
            return np.tanh(mean)
        std = np.exp(np.clip(log_std, LOG_STD_MIN, LOG_STD_MAX))
        return np.tanh(mean + std * rng.standard_normal(mean.shape).astype(np.float32))

    @torch.no_grad()
    def q_min(self, x: np.ndarray, action: np.ndarray) -> np.ndarray:
        """min(Q1, Q2) of a batch of inputs and actions."""
        xa = torch.from_numpy(np.concatenate([x, action], axis=-1).astype(np.float32))
        return self.critics(xa).min(dim=0).values.squeeze(-1).numpy()

    # --- learning ----------------------------------------------------------------------
    def store(self, x, action, reward, next_x, done) -> None:
        self.buffer.add(x=x, action=action, reward=reward, next_x=next_x, done=done)

    def update(self, n: int) -> UpdateStats:
        """``n`` gradient steps (none while the replay is below a minibatch)."""
        stats = UpdateStats()
        if len(self.buffer) < self.cfg.batch_size or n <= 0:
            return stats
        for _ in range(n):
            stats = self._gradient_step(self.buffer.sample(self.rng, self.cfg.batch_size))
        self._actor_layers = None
        return stats

    @torch.no_grad()
    def _gradient_step(self, batch: dict[str, np.ndarray]) -> UpdateStats:
        """One step of critics, actor and temperature (Haarnoja et al. 2018, Algorithm 1), by hand."""
        cfg, n, actions = self.cfg, len(batch["reward"]), self.n_actions
        x, next_x = torch.from_numpy(batch["x"]), torch.from_numpy(batch["next_x"])
        not_done = 1.0 - torch.from_numpy(batch["done"].astype(np.float32))
        alpha = float(self.log_alpha.exp())

        # the soft target: r + gamma (1 - done) (min Q_target(s', a') - alpha log pi(a' | s'))
        next_action, next_logp = self._actor_kernel.forward(next_x)
        next_q = self._target_kernel.forward(torch.cat([next_x, next_action], 1)).min(dim=0).values.squeeze(-1)
        target = torch.from_numpy(batch["reward"]) + cfg.gamma * not_done * (next_q - alpha * next_logp)

        # both critics on the mean squared error: d/dq of mean((q - target)^2) is 2 (q - target) / n
        q = self._critic_kernel.forward(torch.cat([x, torch.from_numpy(batch["action"])], 1)).squeeze(-1)
        error = q - target
        self._critic_kernel.backward((error * (2.0 / n)).unsqueeze(-1))
        adamw_step(self.critic_opt)

        # the actor on mean(alpha log pi(a | s) - min Q(s, a)), a reparameterised, the critics held
        action, logp = self._actor_kernel.forward(x)
        q_pi = self._critic_kernel.forward(torch.cat([x, action], 1)).squeeze(-1)
        q_min, lower = q_pi.min(dim=0)
        d_q = torch.zeros(2, n, 1)
        d_q[lower, torch.arange(n), 0] = -1.0 / n
        d_input = self._critic_kernel.backward(d_q, weight_grads=False, input_grad=True)
        self._actor_kernel.backward(d_input[:, -actions:], torch.full((n,), alpha / n))
        adamw_step(self.actor_opt)

        # the temperature on -mean(log alpha (log pi + target entropy))
        self.log_alpha.grad = -(logp + self.target_entropy).mean()
        adamw_step(self.alpha_opt)

        torch._foreach_lerp_(self._target_params, self._critic_params, cfg.tau)
        self.gradient_steps += 1
        return UpdateStats(
            critic_loss=float(error.square().mean(dim=1).sum()),
            actor_loss=float((alpha * logp - q_min).mean()),
            alpha=float(self.log_alpha.exp()),
            q_mean=float(q[0].mean()),
        )

    # --- checkpoints (tensors, arrays and numbers only) --------------------------------
    def state_dict(self) -> dict:
        return {
            "actor": self.actor.state_dict(),
            "critics": self.critics.state_dict(),
            "targets": self.targets.state_dict(),
            "log_alpha": self.log_alpha.detach().clone(),
            "actor_opt": self.actor_opt.state_dict(),
            "critic_opt": self.critic_opt.state_dict(),
            "alpha_opt": self.alpha_opt.state_dict(),
            "buffer": self.buffer.state_dict(),
            "gradient_steps": self.gradient_steps,
        }

    def load_state_dict(self, state: dict) -> None:
        self.actor.load_state_dict(state["actor"])
        self.critics.load_state_dict(state["critics"])
        self.targets.load_state_dict(state["targets"])
        with torch.no_grad():
            self.log_alpha.copy_(state["log_alpha"])
        self.actor_opt.load_state_dict(state["actor_opt"])
        self.critic_opt.load_state_dict(state["critic_opt"])
        self.alpha_opt.load_state_dict(state["alpha_opt"])
        self.buffer.load_state_dict(state["buffer"])
        self.gradient_steps = int(state["gradient_steps"])
        self._actor_layers = None


def store_with_hindsight(
    sac: GoalSAC,
    world,
    obs: np.ndarray,
    nexts: np.ndarray,
    actions: np.ndarray,
    targets: np.ndarray,
    her: HERConfig,
    rng: np.random.Generator,
) -> None:
    """An episode's transitions into ``sac``'s replay: each toward its own target, rewarded by the
    world's success rule (0 on arrival, else -1; arrival terminal), and 'future' copies toward
    positions reached later in the episode.

    Args:
        sac: The learner whose replay takes them.
        world: A continuous world (``features``, ``reached``).
        obs, nexts: (T, 4) observations before and after each transition.
        actions: (T, 2) actions.
        targets: (T, 2) the position each transition aimed at.
        her: The hindsight relabelling.
        rng: The stream of the hindsight goals.
    """
    done = world.reached(nexts[:, :2], targets)
    sac.store(world.features(obs, targets), actions, done - 1.0, world.features(nexts, targets), done)
    picked = future_indices(len(obs), her, rng)
    if picked is None:
        return
    index, future = picked
    goals = nexts[future, :2]
    hit = world.reached(nexts[index, :2], goals)
    sac.store(world.features(obs[index], goals), actions[index], hit - 1.0, world.features(nexts[index], goals), hit)
