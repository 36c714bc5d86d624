"""Goal-conditioned Double DQN: a universal value function Q(state, goal, action).

The learner is independent of any episode loop: the flat baselines and the low
level of every hierarchy feed it transitions of pose and goal ids and call
``update``. Thesis §2.6.1.4 and Table A.3.
"""

from __future__ import annotations

import copy
import functools
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import torch
from torch import nn

from subgoal.errors import UpdateProcessError, UsageError
from subgoal.learners.kernels import MLPKernel, adamw_step
from subgoal.learners.networks import (
    Encoder,
    EncodingName,
    mlp,
    numpy_forward,
    numpy_layers,
    on_device,
    validate_learner,
)
from subgoal.learners.replay import ReplayBuffer
from subgoal.learners.update_process import UpdateProcess
from subgoal.worlds.core import N_ACTIONS, World


@dataclass
class DDQNConfig:
    """Goal-conditioned DDQN. Defaults: thesis Table A.3 unless noted.

    Attributes:
        hidden: Hidden layer widths. Table A.3: (128,)*4; the original code (256, 256).
        encoding: ``"raw"`` (the original's unscaled integers), ``"onehot"`` (scaled
            x, y and one-hot direction) or ``"grid"`` (one-hot column, row and direction).
            Raw is the default by measurement: on Empty 15x15 it gave shorter paths than
            onehot (benchmarks/ddqn_variants.py, docs/results/development.md).
        lr: AdamW learning rate (Table A.3: 3e-4).
        weight_decay: AdamW weight decay (torch default 0.01, "AdamW (default)").
        gamma: Discount (Table A.3: 1).
        tau: Soft target update after every gradient step (Table A.3: 0.005).
        buffer_size: Replay capacity (Table A.3: 5e5).
        batch_size: Minibatch (Table A.2: 256).
        updates_per_episode: Gradient steps after every episode (original: 5).
        device: Where the networks live and learn (``cpu``, ``cuda``, ...); acting reads a numpy copy.
    """

    hidden: tuple[int, ...] = (128, 128, 128, 128)
    encoding: EncodingName = "raw"
    lr: float = 3e-4
    weight_decay: float = 0.01
    gamma: float = 1.0
    tau: float = 0.005
    buffer_size: int = 500_000
    batch_size: int = 256
    updates_per_episode: int = 5
    device: str = "cpu"

    def validate(self, prefix: str = "") -> None:
        validate_learner(self, prefix)


# Q rows kept between updates (``known_q``; about 200 bytes each): a test's distinct pairs many times over.
MAX_ACT_ROWS = 200_000


def best_action(q: np.ndarray, exclude: set[int] | frozenset[int] = frozenset()) -> int:
    """The action of highest value outside ``exclude`` (the plain greedy one if it holds them all);
    ties go to the lowest action."""
    if exclude and len(exclude) < q.shape[-1]:
        q = q.copy()
        q[list(exclude)] = -np.inf
    return int(np.argmax(q))


TRANSITION_FIELDS = {
    "state": np.int32,
    "action": np.int8,
    "reward": np.float32,
    "next_state": np.int32,
    "goal": np.int32,
    "done": np.bool_,
}


@dataclass
class UpdateStats:
    loss: float = float("nan")
    q_mean: float = float("nan")
    extra: dict = field(default_factory=dict)


def no_update() -> UpdateStats:
    """The stats of an update with nothing to do (an empty buffer, no steps asked for)."""
    return UpdateStats()


class DDQNSteps:
    """The DDQN's gradient steps on given minibatches: the online and target networks, their
    optimiser and the TD target. Apart from the buffer and the acting, so that the steps can
    run in another process on the same weights (``UpdateProcess``).

    Args:
        q, q_target: The online and target networks.
        encoder: The input features by pose and goal id.
        cfg: Hyper-parameters (learning rate, weight decay, discount, tau).
    """

    def __init__(self, q: nn.Sequential, q_target: nn.Sequential, encoder: Encoder, cfg: DDQNConfig):
        self.q, self.q_target, self.encoder, self.cfg = q, q_target, encoder, cfg
        self.optimizer = torch.optim.AdamW(q.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay, fused=True)
        self._online = list(q.parameters())
        self._target = list(q_target.parameters())
        self._q_kernel = MLPKernel.of(q)
        self._target_kernel = MLPKernel.of(q_target)

    @torch.no_grad()
    def td_target(self, batch: dict[str, np.ndarray]) -> torch.Tensor:
        """r + gamma * (1 - done) * Q_target(s', argmax_a Q_online(s', a)): Double DQN, the
        online net picks the next action and the target net scores it."""
        x_next = self.encoder.inputs(batch["next_state"], batch["goal"])
        best = self.q(x_next).argmax(dim=1, keepdim=True)
        return self._bootstrap(batch, self.q_target(x_next).gather(1, best).squeeze(1))

    def _bootstrap(self, batch: dict[str, np.ndarray], next_q: torch.Tensor) -> torch.Tensor:
        not_done = on_device(~batch["done"], self.encoder.device).float()
        return on_device(batch["reward"], self.encoder.device) + self.cfg.gamma * not_done * next_q

    @torch.no_grad()
    def gradient_step(self, batch: dict[str, np.ndarray]):
        """One step on the mean squared TD error, as ``td_target`` defines it, by hand (kernels.py):
        the online net runs s and s' in one product, and learns from the s rows only."""
        n = len(batch["action"])
        states = np.concatenate([batch["state"], batch["next_state"]])
        x = self.encoder.inputs(states, np.concatenate([batch["goal"], batch["goal"]]))
        q_all = self._q_kernel.forward(x)[0]
        best = q_all[n:].argmax(dim=1, keepdim=True)
        target = self._bootstrap(batch, self._target_kernel.forward(x[n:])[0].gather(1, best).squeeze(1))
        action = on_device(batch["action"].astype(np.int64), self.encoder.device).unsqueeze(1)
        q = q_all[:n].gather(1, action).squeeze(1)
        error = q - target
        d_out = torch.zeros(1, n, N_ACTIONS, device=self.encoder.device)
        d_out[0].scatter_(1, action, (error * (2.0 / n)).unsqueeze(1))  # d mean(error^2) / dq
        self._q_kernel.backward(d_out)
        adamw_step(self.optimizer)
        torch._foreach_lerp_(self._target, self._online, self.cfg.tau)
        return error.square().mean(), q.mean()

    def run(self, batches: list[dict[str, np.ndarray]]) -> UpdateStats:
        losses, qs = zip(*(self.gradient_step(batch) for batch in batches))
        return UpdateStats(loss=float(torch.stack(losses).mean()), q_mean=float(torch.stack(qs).mean()))

    # The runner interface GoalDDQN drives (UpdateProcess offers the same).
    def submit(self, batches: list[dict[str, np.ndarray]]) -> Callable[[], UpdateStats]:
        stats = self.run(batches)
        return lambda: stats

    def optimizer_state(self) -> dict:
        return self.optimizer.state_dict()

    def load_optimizer_state(self, state: dict) -> None:
        self.optimizer.load_state_dict(state)


class GoalDDQN:
    """Double DQN over (pose id, goal id) with its own replay buffer.

    Args:
        world: Supplies the encodings and the sizes.
        cfg: Hyper-parameters.
        rng: Generator for replay sampling.
    """

    def __init__(self, world: World, cfg: DDQNConfig, rng: np.random.Generator):
        cfg.validate()
        self.cfg = cfg
        self.world = world
        self.rng = rng
        self.encoder = Encoder(world, cfg.encoding, cfg.device)
        n_in = self.encoder.pose_dim + self.encoder.goal_dim
        self.q = mlp(n_in, tuple(cfg.hidden), N_ACTIONS).to(cfg.device)
        self.q_target = mlp(n_in, tuple(cfg.hidden), N_ACTIONS).to(cfg.device)
        self.q_target.load_state_dict(self.q.state_dict())
        self.q_target.requires_grad_(False)
        self.steps = DDQNSteps(self.q, self.q_target, self.encoder, cfg)
        self._runner: DDQNSteps | UpdateProcess = self.steps
        self.buffer = ReplayBuffer(cfg.buffer_size, TRANSITION_FIELDS)
        self.version = 0  # bumped by every update; greedy caches key on it
        self._numpy_version = -1
        self._numpy_layers: list[tuple[np.ndarray, np.ndarray]] = []
        self._rows: dict[tuple[int, int], np.ndarray] = {}  # the kept Q rows at ``_numpy_version``
        self._pose_np, self._goal_np = self.encoder.pose_np, self.encoder.goal_np
        self.gradient_steps = 0

    # --- acting -------------------------------------------------------------------
    @torch.no_grad()
    def q_values(self, poses, goals) -> np.ndarray:
        """(n, 3) Q values of pose/goal id pairs, one batched forward."""
        return self.q(self.encoder.inputs(poses, goals)).cpu().numpy()

    @torch.no_grad()
    def greedy(self, poses, goals) -> np.ndarray:
        """Greedy actions for a batch of (pose, goal) ids; ties go to the lowest action."""
        return self.q(self.encoder.inputs(poses, goals)).argmax(dim=1).cpu().numpy()

    @torch.no_grad()
    def greedy_table(self, goal: int) -> list[int]:
        """Greedy action of every pose for one goal: one forward pass over all poses.

        The weights do not change within an episode, so a flat episode acts from
        this table with no network call per step.
        """
        poses = np.arange(self.world.n_poses)
        return self.greedy(poses, np.full(self.world.n_poses, goal)).tolist()

    def numpy_q(self, poses, goals) -> np.ndarray:
        """Q values on a numpy copy of the weights, refreshed whenever they changed: a few
        samples cost microseconds, where a torch call costs its fixed overhead."""
        self._refresh_numpy()
        h = np.concatenate([self._pose_np[poses], self._goal_np[goals]], axis=-1)
        return numpy_forward(self._numpy_layers, h)

    def _refresh_numpy(self) -> None:
        if self._numpy_version != self.version:
            self._numpy_layers = numpy_layers(self.q)
            self._numpy_version = self.version
            self.forget_q()

    def act(self, pose: int, goal: int, exclude: set[int] | frozenset[int] = frozenset()) -> int:
        """Greedy action for one (pose, goal), without torch overhead: the kept row, else ``numpy_q``'s
        remembered, then ``best_action``, as a low run reads its rows (``LowLevel.walk``, which yields
        the read instead). With ``exclude``, the best action outside it (the plain greedy one if it
        holds them all)."""
        q = self.known_q(pose, goal)
        if q is None:
            q = self.remember_q(pose, goal, self.numpy_q(pose, goal))
        return best_action(q, exclude)

    def known_q(self, pose: int, goal: int) -> np.ndarray | None:
        """The pair's Q row if it was computed since the last update, else None.

        Between updates the weights stand still, so each pair's Q row is computed once: a test's
        greedy runs ask for the same pairs again and again (9 times in 10 on Spiral-21x21)."""
        self._refresh_numpy()
        return self._rows.get((pose, goal))

    def forget_q(self) -> None:
        """Drop the kept Q rows (``known_q``)."""
        self._rows.clear()

    def remember_q(self, pose: int, goal: int, q: np.ndarray) -> np.ndarray:
        """Keep the pair's Q row (``numpy_q``'s) until the next update; returns it."""
        if len(self._rows) >= MAX_ACT_ROWS:
            self._rows.clear()
        self._rows[(pose, goal)] = q
        return q

    def expected_steps(self, poses, goals) -> np.ndarray:
        """The greedy value read as the steps to reach each goal id from each pose.

        A step costs -1 and the arriving step 0 (``done - 1``), so with discount g the value of
        a goal d steps away is -(1 - g**(d-1)) / (1 - g): for g = 1 (Table A.3) d = 1 - max Q.
        """
        poses, goals = np.asarray(poses, dtype=np.int64), np.asarray(goals, dtype=np.int64)
        return self._steps_of_value(self.numpy_q(poses, goals).max(axis=-1))

    @torch.no_grad()
    def expected_steps_in_bulk(self, poses, goals, chunk: int = 4096) -> np.ndarray:
        """``expected_steps`` for pairs by the hundred thousand (a planner weighing a graph).

        torch's fused products on chunks whose activations stay in cache (4,096 rows of 128 floats:
        2 MB) run about twice as fast as the numpy copy's products on one large array, whose bias
        and ReLU passes stream through memory; the values agree with ``expected_steps`` to float32
        rounding (``benchmarks/sorb_speed.py`` times both)."""
        poses, goals = np.asarray(poses, dtype=np.int64), np.asarray(goals, dtype=np.int64)
        v = np.empty(len(poses), dtype=np.float32)
        for lo in range(0, len(poses), chunk):
            x = self.encoder.inputs(poses[lo : lo + chunk], goals[lo : lo + chunk])
            v[lo : lo + chunk] = self.q(x).amax(dim=1).cpu().numpy()
        return self._steps_of_value(v)

    def _steps_of_value(self, v: np.ndarray) -> np.ndarray:
        g = self.cfg.gamma
        if g == 1.0:
            return 1.0 - v
        return 1.0 + np.log(np.clip(1.0 + (1.0 - g) * v, 1e-12, None)) / np.log(g)

    # --- learning -------------------------------------------------------------------
    def store(self, state, action, reward, next_state, goal, done) -> None:
        self.buffer.add(state=state, action=action, reward=reward, next_state=next_state, goal=goal, done=done)

    def update(self, n_steps: int | None = None) -> UpdateStats:
        """``n_steps`` gradient steps (default ``updates_per_episode``) on minibatches."""
        return self.update_async(n_steps)()

    def update_async(self, n_steps: int | None = None) -> Callable[[], UpdateStats]:
        """Start ``n_steps`` gradient steps; the returned call waits for them and gives their stats.

        The minibatches are drawn here, so the replay stream is the same wherever the steps run.
        In this process the steps run at once; after ``run_updates_in_process`` they run in the
        update process while the caller does other work. Act only after the returned call."""
        n_steps = self.cfg.updates_per_episode if n_steps is None else n_steps
        if len(self.buffer) == 0 or n_steps == 0:
            return no_update
        batches = [self.buffer.sample(self.rng, self.cfg.batch_size) for _ in range(n_steps)]
        pending = self._runner.submit(batches)

        def finish() -> UpdateStats:
            stats = pending()
            self.gradient_steps += n_steps
            self.version += 1
            return stats

        return finish

    def run_updates_in_process(self, threads: int) -> None:
        """From now on the gradient steps run in a child process on the same (shared) weights."""
        if self.encoder.device.type != "cpu":
            raise UsageError(f"protocol.update_process shares CPU memory; the low level is on {self.cfg.device}")
        if isinstance(self._runner, DDQNSteps):
            self.q.share_memory()  # in place: the parent acts with what the child writes
            self.q_target.share_memory()
            # The encoder goes as a copy: sharing moves a tensor's storage, and numpy views of the
            # old storage (the acting tables) would be left pointing at freed memory.
            make_steps = functools.partial(DDQNSteps, self.q, self.q_target, copy.deepcopy(self.encoder), self.cfg)
            self._runner = UpdateProcess(make_steps, self.steps.optimizer_state(), threads)

    def close(self) -> None:
        """Stop the update process, if any; the learner goes on updating in this process."""
        runner = self._runner
        if not isinstance(runner, UpdateProcess):
            return
        try:
            state = runner.optimizer_state()
        except UpdateProcessError:  # already reported; the dead runner stays, so any later update says so
            runner.close()
            return
        runner.close()
        # Sharing moved the weights' storage: steps built before it would write to the old one.
        self.steps = DDQNSteps(self.q, self.q_target, self.encoder, self.cfg)
        self._runner = self.steps
        self.steps.load_optimizer_state(state)

    @torch.no_grad()
    def td_target(self, batch: dict[str, np.ndarray]) -> torch.Tensor:
        return self.steps.td_target(batch)

    # --- checkpointing --------------------------------------------------------------
    def state_dict(self) -> dict:
        return {
            "q": self.q.state_dict(),
            "q_target": self.q_target.state_dict(),
            "optimizer": self._runner.optimizer_state(),
            "buffer": self.buffer.state_dict(),
            "gradient_steps": self.gradient_steps,
        }

    def load_state_dict(self, state: dict) -> None:
        self.q.load_state_dict(state["q"])
        self.q_target.load_state_dict(state["q_target"])
        self._runner.load_optimizer_state(state["optimizer"])
        self.buffer.load_state_dict(state["buffer"])
        self.gradient_steps = int(state["gradient_steps"])
        self.version += 1
