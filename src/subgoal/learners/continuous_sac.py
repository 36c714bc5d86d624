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
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from subgoal.learners.her import HERConfig, future_indices
from subgoal.learners.networks import check_widths_fit, mlp, numpy_forward
from subgoal.learners.replay import ReplayBuffer

LOG_STD_MIN, LOG_STD_MAX = -20.0, 2.0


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
        self.actor = mlp(n_in, cfg.hidden, 2 * n_actions)
        self.critics = nn.ModuleList([mlp(n_in + n_actions, cfg.hidden, 1) for _ in range(2)])
        self.targets = nn.ModuleList([mlp(n_in + n_actions, cfg.hidden, 1) for _ in range(2)])
        self.targets.load_state_dict(self.critics.state_dict())
        self.targets.requires_grad_(False)
        self.log_alpha = torch.tensor(math.log(cfg.init_alpha), requires_grad=True)
        self.target_entropy = -cfg.target_entropy_scale * n_actions
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=cfg.lr)
        self.critic_opt = torch.optim.Adam(self.critics.parameters(), lr=cfg.lr)
        self.alpha_opt = torch.optim.Adam([self.log_alpha], lr=cfg.lr)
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
        if self._actor_layers is None:
            linear = [m for m in self.actor if isinstance(m, nn.Linear)]
            self._actor_layers = [(m.weight.detach().numpy().T.copy(), m.bias.detach().numpy().copy()) for m in linear]
        return self._actor_layers

    def act(self, x: np.ndarray, rng: np.random.Generator | None = None) -> np.ndarray:
        """Actions for a batch of inputs: the squashed mean (greedy), or with ``rng`` a sample."""
        out = numpy_forward(self._layers(), np.asarray(x, dtype=np.float32))
        mean, log_std = out[..., : self.n_actions], out[..., self.n_actions :]
        if rng is None:
            return np.tanh(mean)
        std = np.exp(np.clip(log_std, LOG_STD_MIN, LOG_STD_MAX))
        return np.tanh(mean + std * rng.standard_normal(mean.shape).astype(np.float32))

    # --- learning ----------------------------------------------------------------------
    def store(self, x, action, reward, next_x, done) -> None:
        self.buffer.add(x=x, action=action, reward=reward, next_x=next_x, done=done)

    def _sample_action(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        out = self.actor(x)
        mean, log_std = out[:, : self.n_actions], out[:, self.n_actions :].clamp(LOG_STD_MIN, LOG_STD_MAX)
        std = log_std.exp()
        u = mean + std * torch.randn_like(mean)
        action = torch.tanh(u)
        # log-density of the squashed sample: the Gaussian's less the tanh's Jacobian (its stable form)
        gaussian = (-0.5 * ((u - mean) / std) ** 2 - log_std - 0.5 * math.log(2 * math.pi)).sum(-1)
        jacobian = (2 * (math.log(2) - u - F.softplus(-2 * u))).sum(-1)
        return action, gaussian - jacobian

    def _q(self, nets: nn.ModuleList, x: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        xa = torch.cat([x, action], dim=-1)
        return torch.min(nets[0](xa), nets[1](xa)).squeeze(-1)

    def update(self, n: int) -> UpdateStats:
        """``n`` gradient steps (none while the replay is below a minibatch)."""
        cfg, stats = self.cfg, UpdateStats()
        if len(self.buffer) < cfg.batch_size or n <= 0:
            return stats
        for _ in range(n):
            batch = self.buffer.sample(self.rng, cfg.batch_size)
            x, next_x = torch.from_numpy(batch["x"]), torch.from_numpy(batch["next_x"])
            action = torch.from_numpy(batch["action"])
            reward = torch.from_numpy(batch["reward"])
            not_done = 1.0 - torch.from_numpy(batch["done"].astype(np.float32))
            alpha = self.log_alpha.exp().detach()
            with torch.no_grad():
                next_action, next_logp = self._sample_action(next_x)
                soft = self._q(self.targets, next_x, next_action) - alpha * next_logp
                target = reward + cfg.gamma * not_done * soft
            xa = torch.cat([x, action], dim=-1)
            q1, q2 = self.critics[0](xa).squeeze(-1), self.critics[1](xa).squeeze(-1)
            critic_loss = F.mse_loss(q1, target) + F.mse_loss(q2, target)
            self.critic_opt.zero_grad(set_to_none=True)
            critic_loss.backward()
            self.critic_opt.step()

            new_action, logp = self._sample_action(x)
            self.critics.requires_grad_(False)
            actor_loss = (alpha * logp - self._q(self.critics, x, new_action)).mean()
            self.critics.requires_grad_(True)
            self.actor_opt.zero_grad(set_to_none=True)
            actor_loss.backward()
            self.actor_opt.step()
            alpha_loss = -(self.log_alpha * (logp.detach() + self.target_entropy)).mean()
            self.alpha_opt.zero_grad(set_to_none=True)
            alpha_loss.backward()
            self.alpha_opt.step()

            with torch.no_grad():
                for target_p, p in zip(self.targets.parameters(), self.critics.parameters()):
                    target_p.lerp_(p, cfg.tau)
            self.gradient_steps += 1
        self._actor_layers = None
        stats.critic_loss, stats.actor_loss = critic_loss.item(), actor_loss.item()
        stats.alpha, stats.q_mean = self.log_alpha.exp().item(), q1.mean().item()
        return stats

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
