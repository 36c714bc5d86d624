"""Flat goal-conditioned SAC with hindsight relabelling: the baseline of the continuous worlds.

One training episode, top to bottom:

1. draw a start and a goal position from the world's reset distribution;
2. act with the stochastic actor (uniformly at random for the first ``sac.learning_starts``
   environment steps) until the goal is within the environment's success radius or the step limit;
3. store the transitions, rewarded by the environment's own ``compute_reward`` (0 on success,
   else -1, a success terminal), and with HER their 'future' relabellings onto positions the
   episode reached later (Andrychowicz et al. 2017: k = 4);
4. take ``sac.updates_per_step`` gradient steps per environment step of the episode.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from subgoal.algorithms.base import SUCCESS, TIMEOUT, Algorithm, EpisodeStats, TestResults, Trace
from subgoal.learners.continuous_sac import ContinuousSACConfig, GoalSAC, store_with_hindsight
from subgoal.learners.her import HERConfig

TEST_BATCH = 250  # episodes stepped side by side in a test


@dataclass
class SACHERConfig:
    """Flat SAC+HER.

    Attributes:
        sac: The goal-conditioned SAC (Haarnoja et al. 2018).
        her: Hindsight relabelling: k = 4 'future' goals a transition, its own next position
            among them (Andrychowicz et al.'s k; inclusive as Stable-Baselines3's).
    """

    sac: ContinuousSACConfig = field(default_factory=ContinuousSACConfig)
    her: HERConfig = field(default_factory=lambda: HERConfig(relabels=4))

    def validate(self) -> None:
        self.sac.validate("sac.")
        self.her.validate()


class FlatSACHER(Algorithm):
    """Goal-conditioned SAC with 'future' hindsight relabelling, on a continuous world."""

    name = "sac-her"
    kinds = ("continuous",)

    def __init__(self, world, cfg: SACHERConfig, seed: int):
        super().__init__(world, cfg, seed)
        n_in = world.features(np.zeros((1, 4)), np.zeros((1, 2))).shape[-1]
        self.sac = GoalSAC(n_in, 2, cfg.sac, self.rngs["replay"])
        self.env_steps = 0
        self._sim = world.batch(1)

    def _rollout(self, start: np.ndarray, goal: np.ndarray, explore: bool) -> tuple[np.ndarray, np.ndarray, bool]:
        """One episode from ``start`` toward ``goal``: its observations (T + 1, 4), actions (T, 2)
        and whether it reached the goal."""
        world, rng = self.world, self.rngs["explore"]
        obs = [self._sim.reset(start[None])[0]]
        actions, success = [], False
        warmup = explore and self.env_steps < self.cfg.sac.learning_starts
        for _ in range(world.max_steps):
            if warmup:
                action = rng.uniform(-1.0, 1.0, size=2).astype(np.float32)
            else:
                action = self.sac.act(world.features_one(obs[-1], goal), rng if explore else None)[0]
            obs.append(self._sim.step_one(action))
            actions.append(action)
            if world.reached_one(obs[-1][0], obs[-1][1], goal):
                success = True
                break
        return np.asarray(obs), np.asarray(actions, dtype=np.float32), success

    def train_episode(self, episode: int) -> EpisodeStats:
        world = self.world
        start, goal = world.sample_start_goal(self.rngs["episodes"])
        obs, actions, success = self._rollout(start, goal, explore=True)
        T = len(actions)
        self.env_steps += T
        goals = np.repeat(goal[None], T, axis=0)
        store_with_hindsight(self.sac, world, obs[:-1], obs[1:], actions, goals, self.cfg.her, self.rngs["explore"])
        stats = None
        if self.env_steps >= self.cfg.sac.learning_starts:
            stats = self.sac.update(int(round(T * self.cfg.sac.updates_per_step)))
        extra = {"loss": stats.critic_loss, "q_mean": stats.q_mean} if stats else {}
        return EpisodeStats(success=success, steps=T, extra=extra)

    def test(self, starts: np.ndarray, goals: np.ndarray, rng: np.random.Generator) -> TestResults:
        world = self.world
        n = len(starts)
        steps = np.zeros(n, dtype=np.int64)
        success = np.zeros(n, dtype=bool)
        for lo in range(0, n, TEST_BATCH):
            idx = np.arange(lo, min(n, lo + TEST_BATCH))
            sim = world.batch(len(idx))
            obs = sim.reset(starts[idx])
            active = np.arange(len(idx))
            for _ in range(world.max_steps):
                actions = self.sac.act(world.features(obs[active], goals[idx[active]]))
                obs[active] = sim.step(actions, active)
                steps[idx[active]] += 1
                reached = world.reached(obs[active, :2], goals[idx[active]])
                success[idx[active[reached]]] = True
                active = active[~reached]
                if len(active) == 0:
                    break
        return TestResults(steps=steps, success=success, failure=np.where(success, SUCCESS, TIMEOUT))

    def trace(self, start, goal, rng: np.random.Generator) -> Trace:
        obs, _, success = self._rollout(np.asarray(start), np.asarray(goal), explore=False)
        cells = self.world.cells.cell_of(obs[:, :2]).tolist()
        return Trace(
            goal=int(self.world.cells.cell_of(np.asarray(goal))),
            poses=cells,
            stacks=[[] for _ in cells],
            success=success,
            positions=obs[:, :2],
            goal_position=np.asarray(goal),
        )

    def diagnostics(self) -> dict[str, float]:
        return {"replay_size": float(len(self.sac.buffer)), "alpha": self.sac.log_alpha.exp().item()}

    def learner_state(self) -> dict:
        return {"sac": self.sac.state_dict(), "env_steps": self.env_steps}

    def load_learner_state(self, state: dict) -> None:
        self.sac.load_state_dict(state["sac"])
        self.env_steps = int(state["env_steps"])
