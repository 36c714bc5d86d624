"""The learners of a two-level agent and what they learn from: the low DDQN, the high SAC, the
reachability index, and the relabelling of an episode into their replay buffers (Algorithm 4
l. 36-38)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

import numpy as np

from subgoal.hierarchy.episode import EpisodeRecord
from subgoal.hierarchy.reachability import ReachabilityIndex
from subgoal.hierarchy.relabel import MCVariant, mc_tuples
from subgoal.learners.ddqn import DDQNConfig, GoalDDQN, no_update
from subgoal.learners.her import HERConfig, future_relabel
from subgoal.learners.sac import GoalSAC, SACConfig
from subgoal.worlds.core import World

HighReward = Literal["runs", "steps"]
# The high level's learning targets from a batch of Monte-Carlo tuples (default: their returns).
HighTargets = Callable[[GoalSAC, dict[str, np.ndarray]], np.ndarray]


class HierarchyLearners:
    """The two levels' learners, stored into together and updated together.

    Args:
        world: The world learned in.
        low, high, her: The low DDQN's, the high SAC's and the low hindsight relabelling's configs.
        mc_variant: Which Monte-Carlo tuples a chain gives (``relabel.mc_tuples``).
        high_reward: A tuple's cost in low runs (``"runs"``) or primitive steps (``"steps"``).
        high_horizon: H_h, whose negative is the penalty of an illegal proposal (in runs).
        low_learning: Whether the low level takes gradient steps during training.
        rngs: The agent's named streams: ``"replay"`` (low batches), ``"high"`` (the SAC's draws),
            ``"explore"`` (hindsight goals).
        high_targets: Replaces the tuples' returns as the high level's targets (§4.5.4's value estimation).
        high_step_cost: With ``high_reward`` runs, the runs a primitive step adds to a tuple's cost.
        high_max_tuples: At most this many Monte-Carlo tuples an episode, drawn uniformly without
            replacement (from the ``"high"`` stream) among all its chains' tuples; 0 keeps all.
        low_learner: The low level's learner when it is not the grid's DDQN (a continuous world's
            ``ContinuousLowLearner``, which stores the episode's continuous runs itself).
    """

    def __init__(
        self,
        world: World,
        low: DDQNConfig,
        high: SACConfig,
        her: HERConfig,
        mc_variant: MCVariant,
        high_reward: HighReward,
        high_horizon: int,
        low_learning: bool,
        rngs: dict[str, np.random.Generator],
        high_targets: HighTargets | None = None,
        high_step_cost: float = 0.0,
        high_max_tuples: int = 0,
        low_learner=None,
    ):
        self.world, self.her, self.mc_variant = world, her, mc_variant
        self.high_reward, self.high_horizon, self.low_learning = high_reward, high_horizon, low_learning
        self.high_step_cost = high_step_cost
        self.high_targets, self.high_max_tuples = high_targets, high_max_tuples
        self._her_rng, self._tuple_rng = rngs["explore"], rngs["high"]
        self.low = low_learner if low_learner is not None else GoalDDQN(world, low, rngs["replay"])
        self.high = GoalSAC(world, high, rngs["high"])
        self.reachable = ReachabilityIndex(world)

    def store(self, record: EpisodeRecord) -> None:
        """Algorithm 4 l. 36-37: Monte-Carlo tuples of every chain and the penalties into the high
        replay, every low transition and its hindsight copies into the low replay."""
        tuples = self._episode_tuples(record)
        if tuples is not None:
            targets = tuples["reward"] if self.high_targets is None else self.high_targets(self.high, tuples)
            g_of = self.world.goal_of_pose
            self.high.store(
                tuples["state"],
                self.high.grid_ids(g_of(tuples["action"])),
                targets,
                tuples["next_state"],
                g_of(tuples["goal"]),
                tuples["done"],
            )
        if record.penalties:
            s, a, t = (np.array(x, dtype=np.int64) for x in zip(*record.penalties))
            if self.high_reward == "steps":
                penalty = -float(self.world.max_steps)
            else:
                penalty = -(self.high_horizon + self.high_step_cost * self.world.max_steps)
            self.high.store(s, a, np.full(len(s), penalty, np.float32), s, t, np.ones(len(s), bool))
        if record.low_trajectories is not None:
            self.low.store_trajectories(record.low_trajectories)
            return
        pieces = record.low_pieces or [0]
        for lo, hi in zip(pieces, pieces[1:] + [len(record.low_states)]):
            self.store_low(
                record.low_states[lo:hi], record.low_actions[lo:hi], record.low_next[lo:hi], record.low_goals[lo:hi]
            )

    def _episode_tuples(self, record: EpisodeRecord) -> dict[str, np.ndarray] | None:
        """The Monte-Carlo tuples of all the episode's chains, at most ``high_max_tuples`` of them."""
        per_chain = [
            mc_tuples(chain.states, self.mc_variant, self._cumulative_costs(chain), chain.starts)
            for chain in record.chains
        ]
        per_chain = [t for t in per_chain if t is not None]
        if not per_chain:
            return None
        tuples = (
            per_chain[0]
            if len(per_chain) == 1
            else {k: np.concatenate([t[k] for t in per_chain]) for k in per_chain[0]}
        )
        n = len(tuples["state"])
        if self.high_max_tuples and n > self.high_max_tuples:
            keep = np.sort(self._tuple_rng.choice(n, self.high_max_tuples, replace=False))
            tuples = {k: v[keep] for k, v in tuples.items()}
        return tuples

    def _cumulative_costs(self, chain) -> np.ndarray | None:
        """The cost up to each chain state, where a tuple's cost is not its count of runs."""
        if self.high_reward == "steps":
            return np.asarray(chain.costs)
        if self.high_step_cost:
            return np.arange(len(chain.costs)) + self.high_step_cost * np.asarray(chain.costs)
        return None  # runs: mc_tuples counts them

    def store_low(self, states, actions, nexts, goals) -> None:
        """One continuous piece of low transitions and its hindsight copies."""
        if not states:
            return
        states, nexts = np.asarray(states, np.int32), np.asarray(nexts, np.int32)
        actions, goals = np.asarray(actions, np.int8), np.asarray(goals, np.int32)
        next_goal = self.world.goal_of_pose(nexts.astype(np.int64))
        done = next_goal == goals
        self.low.store(states, actions, done - 1.0, nexts, goals, done)
        her = future_relabel(next_goal, done, self.her, self._her_rng)
        if her is not None:
            i = her["index"]
            self.low.store(states[i], actions[i], her["reward"], nexts[i], her["goal"], her["done"])

    def update(self) -> tuple[float, float]:
        """Algorithm 4 l. 38: both levels' gradient steps, the low level's beside the high level's when
        it has a process of its own; returns (low loss, high loss)."""
        low_steps = self.low.update_async() if self.low_learning else no_update
        high_loss = self.high.update()
        return low_steps().loss, high_loss

    def diagnostics(self) -> dict[str, float]:
        return {"low_replay": float(len(self.low.buffer)), "high_replay": float(len(self.high.buffer))}

    def start_update_process(self, threads: int) -> None:
        self.low.run_updates_in_process(threads)

    def close(self) -> None:
        self.low.close()

    def state_dict(self) -> dict:
        return {"low": self.low.state_dict(), "high": self.high.state_dict(), "reachable": self.reachable.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        self.low.load_state_dict(state["low"])
        self.high.load_state_dict(state["high"])
        self.reachable.load_state_dict(state["reachable"])
