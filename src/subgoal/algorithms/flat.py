"""Flat goal-conditioned DDQN and DDQN+HER, the thesis's baselines (§5.4, Tables 5.4-5.5).

One training episode, top to bottom:

1. draw start pose and goal from the reset distribution;
2. act epsilon-greedily until the goal is reached or the world's step limit;
3. store the transitions, and with HER their 'future' relabellings;
4. take ``updates_per_episode`` gradient steps.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from subgoal.algorithms.base import SUCCESS, TIMEOUT, Algorithm, EpisodeStats, TestResults, Trace
from subgoal.algorithms.options import check_choices
from subgoal.learners.ddqn import DDQNConfig, GoalDDQN
from subgoal.learners.her import HERConfig, future_relabel
from subgoal.learners.schedules import EpsilonConfig
from subgoal.worlds.core import N_ACTIONS, GoalMode, World


@dataclass
class FlatConfig:
    """DDQN (``her.relabels = 0``) or DDQN+HER.

    Attributes:
        q: The goal-conditioned DDQN (Table A.3).
        epsilon: Exploration schedule (Table A.3).
        her: Hindsight relabelling (thesis §3.2; k = 1 'future' including the
            transition itself, as the original).
        goal_mode: ``"pose"``: 3-D goals as in the thesis's baselines.
    """

    q: DDQNConfig = field(default_factory=DDQNConfig)
    epsilon: EpsilonConfig = field(default_factory=EpsilonConfig)
    her: HERConfig = field(default_factory=HERConfig)
    goal_mode: GoalMode = "pose"

    def validate(self) -> None:
        self.q.validate("q.")
        self.epsilon.validate()
        self.her.validate()
        check_choices(self)


class FlatDDQN(Algorithm):
    """Goal-conditioned DDQN, with or without hindsight relabelling."""

    name = "ddqn"

    def __init__(self, world: World, cfg: FlatConfig, seed: int):
        super().__init__(world, cfg, seed)
        self.q = GoalDDQN(world, cfg.q, self.rngs["replay"])
        self._next = world.next_pose.tolist()
        self._goal_of = world.goal_of_pose(np.arange(world.n_poses)).tolist()

    def exploration(self, episode: int) -> float:
        return self.cfg.epsilon(episode)

    def train_episode(self, episode: int) -> EpisodeStats:
        world, rng = self.world, self.rngs["explore"]
        start, goal = world.sample_start_goal(self.rngs["episodes"])
        eps = self.cfg.epsilon(episode)
        greedy = self.q.greedy_table(goal)  # weights are fixed until the update below
        limit = world.max_steps
        explore = (rng.random(limit) < eps).tolist()
        random_action = rng.integers(N_ACTIONS, size=limit).tolist()

        poses, actions = [start], []
        pose, success, slip = start, False, world.slip
        for t in range(limit):
            action = random_action[t] if explore[t] else greedy[pose]
            pose = self._next[pose][world.slipped(action) if slip else action]
            actions.append(action)
            poses.append(pose)
            if self._goal_of[pose] == goal:
                success = True
                break

        states = np.asarray(poses[:-1], dtype=np.int32)
        next_states = np.asarray(poses[1:], dtype=np.int32)
        next_goal = world.goal_of_pose(next_states.astype(np.int64))
        done = next_goal == goal
        action_array = np.asarray(actions, np.int8)
        self.q.store(states, action_array, done - 1.0, next_states, np.full(len(states), goal), done)
        relabelled = future_relabel(next_goal, done, self.cfg.her, rng)
        if relabelled is not None:
            i = relabelled["index"]
            self.q.store(
                states[i], action_array[i], relabelled["reward"], next_states[i], relabelled["goal"], relabelled["done"]
            )
        stats = self.q.update()
        return EpisodeStats(success=success, steps=len(actions), extra={"loss": stats.loss, "q_mean": stats.q_mean})

    def test(self, starts: np.ndarray, goals: np.ndarray, rng: np.random.Generator) -> TestResults:
        world = self.world
        n = len(starts)
        poses = np.asarray(starts, dtype=np.int64).copy()
        goals = np.asarray(goals, dtype=np.int64)
        steps = np.zeros(n, dtype=np.int64)
        success = np.zeros(n, dtype=bool)
        active = np.arange(n)
        for _ in range(world.max_steps):
            actions = world.slipped_all(self.q.greedy(poses[active], goals[active]))
            poses[active] = world.next_pose[poses[active], actions]
            steps[active] += 1
            reached = world.goal_of_pose(poses[active]) == goals[active]
            success[active[reached]] = True
            active = active[~reached]
            if len(active) == 0:
                break
        failure = np.where(success, SUCCESS, TIMEOUT)
        return TestResults(steps=steps, success=success, failure=failure)

    def trace(self, start: int, goal: int, rng: np.random.Generator) -> Trace:
        greedy = self.q.greedy_table(goal)
        poses, pose = [start], start
        for _ in range(self.world.max_steps):
            pose = self._next[pose][self.world.slipped(greedy[pose]) if self.world.slip else greedy[pose]]
            poses.append(pose)
            if self._goal_of[pose] == goal:
                break
        return Trace(goal=goal, poses=poses, stacks=[[] for _ in poses], success=self._goal_of[pose] == goal)

    def diagnostics(self) -> dict[str, float]:
        return {"replay_size": float(len(self.q.buffer))}

    def learner_state(self) -> dict:
        return {"q": self.q.state_dict()}

    def load_learner_state(self, state: dict) -> None:
        self.q.load_state_dict(state["q"])
