"""HierQ: tabular Hierarchical Actor-Critic with 2 or 3 levels (Levy, Platt and Saenko, "Learning
Multi-Level Hierarchies with Hindsight", ICLR 2019; the tabular form its grid-world results use).

Every level has a Q-table and the same horizon H. Level 0 acts (turn left, turn right, forward)
towards a cell; each level above proposes a cell as the goal of the level below it. Goals are cells
(2-D, as LRGP's). One training episode is ``_Episode.run_level(top, start, goal)``, the paper's
Algorithm 2 at every level:

    for at most H attempts, until this level's goal or a goal of a level above is reached:
        a <- epsilon-greedy action (greedy while a level above tests its subgoal)
        level 0: one step of the world
        level i > 0: run level i-1 towards the cell a; with probability lambda (always, while
                     this level is itself tested) the levels below act greedily: a subgoal test
        hindsight action: store (s, achieved cell, s', g) as if the achieved cell had been proposed
        subgoal test missed: store (s, a, s', g) with the penalty -H, terminal
    hindsight goals: this run's transitions again, towards cells achieved later in it ('future')
    store this run's transitions in the level's replay
    after the episode: Q-learning on minibatches of every level's replay (learners/tabular.py)

Level 0's state is the pose; the levels above see the cell, which is all their goals and actions
speak of (a cell's four directions share one row of the subgoal tables).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from subgoal.algorithms.base import PROPOSALS, SUCCESS, TIMEOUT, Algorithm, EpisodeStats, TestResults, Trace
from subgoal.algorithms.options import check_choices
from subgoal.learners.schedules import EpsilonConfig
from subgoal.learners.tabular import GoalQTable
from subgoal.worlds.core import N_ACTIONS, N_DIRS, World
from subgoal.worlds.limits import check_bytes_fit


@dataclass
class HierQConfig:
    """Tabular HierQ.

    Attributes:
        levels: 2 or 3 (the paper's grid worlds use both).
        horizon: H, the attempts of every level (the paper: one H for all levels); null: the least H
            with H ** levels at least the world's step limit, so the top level can spend the episode.
        alpha: Q-learning rate (ours).
        gamma: Discount (1, as the DDQN of Table A.3; targets are bounded by -H anyway).
        subgoal_test_rate: lambda, how often a proposal is tested (the paper: 0.3).
        relabels: Hindsight goals per transition, drawn from the cells achieved later in the same
            run of the level ('future'; ours: the paper does not fix a number for the tabular form;
            8 chosen on validation draws, benchmarks/hierq_defaults.py).
        buffer_size: Replay capacity of every level (ours: a million keeps a 25k-episode run's
            transitions, chosen on validation draws, benchmarks/hierq_defaults.py).
        batch_size: Minibatch (Table A.2's 256, as the DDQN).
        updates_per_episode: Minibatches per level after every episode (ours).
        epsilon: Exploration at every level (Table A.3's schedule, as every learner here).
        goal_mode: Goals are cells.
    """

    levels: int = 2
    horizon: int | None = None
    alpha: float = 0.5
    gamma: float = 1.0
    subgoal_test_rate: float = 0.3
    relabels: int = 8
    buffer_size: int = 1_000_000
    batch_size: int = 256
    updates_per_episode: int = 10
    epsilon: EpsilonConfig = field(default_factory=EpsilonConfig)
    goal_mode: Literal["position"] = "position"

    def validate(self) -> None:
        if self.levels not in (2, 3):
            raise ValueError(f"agent.levels must be 2 or 3, got {self.levels}")
        if self.horizon is not None and self.horizon < 2:
            raise ValueError(f"agent.horizon must be at least 2, got {self.horizon}")
        if not 0.0 < self.alpha <= 1.0:
            raise ValueError(f"agent.alpha must lie in (0, 1], got {self.alpha}")
        if not 0.0 < self.gamma <= 1.0:
            raise ValueError(f"agent.gamma must lie in (0, 1], got {self.gamma}")
        if not 0.0 <= self.subgoal_test_rate <= 1.0:
            raise ValueError(f"agent.subgoal_test_rate must lie in [0, 1], got {self.subgoal_test_rate}")
        if self.relabels < 0:
            raise ValueError(f"agent.relabels must be >= 0, got {self.relabels}")
        for name in ("buffer_size", "batch_size", "updates_per_episode"):
            if getattr(self, name) <= 0:
                raise ValueError(f"agent.{name} must be positive, got {getattr(self, name)}")
        self.epsilon.validate()
        check_choices(self)

    def horizon_for(self, world: World) -> int:
        if self.horizon is not None:
            return self.horizon
        return max(2, math.ceil(world.max_steps ** (1.0 / self.levels) - 1e-9))


@dataclass
class _Transitions:
    """One run of one level: what it stores, in the order it happened."""

    states: list[int] = field(default_factory=list)
    actions: list[int] = field(default_factory=list)
    next_states: list[int] = field(default_factory=list)
    achieved: list[int] = field(default_factory=list)  # the cell each transition reached
    penalised: list[tuple[int, int, int]] = field(default_factory=list)  # (state, missed subgoal, next state)


class HierQ(Algorithm):
    """Tabular HierQ; see the module docstring for its episode."""

    name = "hierq"
    hierarchical = True

    def __init__(self, world: World, cfg: HierQConfig, seed: int):
        super().__init__(world, cfg, seed)
        cfg.validate()
        self.horizon = cfg.horizon_for(world)
        n_cells, n_poses = world.n_cells, world.n_poses
        need = GoalQTable.bytes_for(n_poses, n_cells, N_ACTIONS) + (cfg.levels - 1) * GoalQTable.bytes_for(
            n_cells, n_cells, n_cells
        )
        need += cfg.levels * cfg.buffer_size * 24
        check_bytes_fit(
            f"world {world.layout.name!r} ({n_cells:,} free cells)", need, f"{cfg.levels}-level HierQ's Q-tables"
        )
        low = -float(self.horizon)
        sizes = [(n_poses, n_cells, N_ACTIONS)] + [(n_cells, n_cells, n_cells)] * (cfg.levels - 1)
        self.tables = [GoalQTable(*size, cfg.alpha, cfg.gamma, low, cfg.buffer_size) for size in sizes]

    def exploration(self, episode: int) -> float:
        return self.cfg.epsilon(episode)

    def train_episode(self, episode: int) -> EpisodeStats:
        start, goal = self.world.sample_start_goal(self.rngs["episodes"])
        run = _Episode(self, eps=self.cfg.epsilon(episode), train=True)
        run.run_level(self.cfg.levels - 1, start, goal, goals_above=(), tested=False)
        for table in self.tables:
            table.update(self.rngs["replay"], self.cfg.updates_per_episode, self.cfg.batch_size)
        return EpisodeStats(success=run.success, steps=run.steps, extra={"subgoals": run.proposals})

    def test(self, starts: np.ndarray, goals: np.ndarray, rng: np.random.Generator) -> TestResults:
        runs = []
        for s, g in zip(starts.tolist(), goals.tolist()):
            run = _Episode(self, eps=0.0, train=False)
            run.run_level(self.cfg.levels - 1, s, g, goals_above=(), tested=False)
            runs.append(run)
        return TestResults(
            steps=np.array([r.steps for r in runs]),
            success=np.array([r.success for r in runs]),
            failure=np.array([r.failure for r in runs]),
            subgoals=np.array([r.proposals for r in runs]),
            low_runs=sum(r.low_runs for r in runs),
            low_successes=sum(r.low_successes for r in runs),
        )

    def trace(self, start: int, goal: int, rng: np.random.Generator) -> Trace:
        run = _Episode(self, eps=0.0, train=False, record=True)
        run.run_level(self.cfg.levels - 1, start, goal, goals_above=(), tested=False)
        return Trace(goal=goal, poses=run.poses, stacks=run.stacks, success=run.success, solution=run.solution)

    def diagnostics(self) -> dict[str, float]:
        return {f"level{i}_updates": float(t.updates) for i, t in enumerate(self.tables)}

    def learner_state(self) -> dict:
        return {f"level{i}": t.state_dict() for i, t in enumerate(self.tables)}

    def load_learner_state(self, state: dict) -> None:
        for i, table in enumerate(self.tables):
            table.load_state_dict(state[f"level{i}"])


class _Episode:
    """One episode of HierQ: the recursion over levels and what it counts."""

    def __init__(self, agent: HierQ, eps: float, train: bool, record: bool = False):
        self.agent, self.world, self.eps, self.train = agent, agent.world, eps, train
        self.rng = agent.rngs["explore"]
        self.horizon = agent.horizon
        self.steps = 0
        self.proposals = 0
        self.low_runs = 0
        self.low_successes = 0
        self.success = False
        self.targets: list[int] = [-1] * agent.cfg.levels  # the goal each level pursues now
        self.record = record
        self.poses: list[int] = []
        self.stacks: list[list[int]] = []
        self.solution: list[int] = []

    @property
    def failure(self) -> str:
        if self.success:
            return SUCCESS
        return TIMEOUT if self.steps >= self.world.max_steps else PROPOSALS

    def _frame(self, pose: int) -> None:
        if self.record:
            self.poses.append(pose)
            self.stacks.append([t for t in reversed(self.targets[:-1]) if t >= 0])

    def _choose(self, level: int, state: int, goal: int, greedy: bool) -> int:
        table = self.agent.tables[level]
        if self.train and not greedy and self.rng.random() < self.eps:
            return int(self.rng.integers(table.q.shape[2]))
        return table.greedy(state, goal)

    def run_level(self, level: int, pose: int, goal: int, goals_above: tuple[int, ...], tested: bool) -> int:
        """Level ``level`` pursues cell ``goal`` from ``pose`` for at most H attempts; returns the pose
        it ends on. ``tested``: a level above tests its subgoal, so this level and those below act
        greedily."""
        self.targets[level] = goal
        top = level == self.agent.cfg.levels - 1
        if top:
            self._frame(pose)
            self.solution.append(pose)
        if level == 0:
            self.low_runs += 1
        own = _Transitions()
        for _ in range(self.horizon):
            cell = pose // N_DIRS
            if level == 0:
                action = self._choose(0, pose, goal, tested)
                moved = self.world.slipped(action) if self.world.slip else action
                next_pose = int(self.world.next_pose[pose, moved])
                self.steps += 1
                own.states.append(pose)
                own.actions.append(action)
                own.next_states.append(next_pose)
                self._frame(next_pose)
            else:
                action = self._choose(level, cell, goal, tested)
                if top:
                    self.proposals += 1
                test_below = tested or (self.train and self.rng.random() < self.agent.cfg.subgoal_test_rate)
                next_pose = self.run_level(level - 1, pose, action, (goal, *goals_above), test_below)
                reached = next_pose // N_DIRS
                own.states.append(cell)
                own.actions.append(reached)  # the hindsight action
                own.next_states.append(reached)
                if test_below and reached != action:
                    own.penalised.append((cell, action, reached))
                if top:
                    self.solution.append(next_pose)
            pose = next_pose
            own.achieved.append(pose // N_DIRS)
            if pose // N_DIRS == goal or pose // N_DIRS in goals_above or self.steps >= self.world.max_steps:
                break
        here = pose // N_DIRS
        if level == 0 and here == goal:
            self.low_successes += 1
        if top:
            self.success = here == goal
        if self.train:
            self._learn(level, goal, own)
        return pose

    def _learn(self, level: int, goal: int, run: _Transitions) -> None:
        """Store one run of a level: its transitions towards its goal, the missed subgoal tests, and
        the hindsight goals."""
        cfg = self.agent.cfg
        states = np.asarray(run.states, dtype=np.int64)
        actions = np.asarray(run.actions, dtype=np.int64)
        next_states = np.asarray(run.next_states, dtype=np.int64)
        achieved = np.asarray(run.achieved, dtype=np.int64)
        goals = np.full(len(states), goal, dtype=np.int64)
        n = len(states)
        if cfg.relabels and n:
            index = np.repeat(np.arange(n), cfg.relabels)
            later = index + (self.rng.random(len(index)) * (n - index)).astype(np.int64)
            states = np.concatenate([states, states[index]])
            actions = np.concatenate([actions, actions[index]])
            next_states = np.concatenate([next_states, next_states[index]])
            goals = np.concatenate([goals, achieved[later]])
            achieved = np.concatenate([achieved, achieved[index]])
        done = (achieved == goals).astype(np.float32)
        rewards = done - 1.0
        if run.penalised:
            s, a, s2 = (np.asarray(column, dtype=np.int64) for column in zip(*run.penalised))
            states = np.concatenate([states, s])
            actions = np.concatenate([actions, a])
            next_states = np.concatenate([next_states, s2])
            goals = np.concatenate([goals, np.full(len(s), goal)])
            rewards = np.concatenate([rewards, np.full(len(s), -float(self.horizon), dtype=np.float32)])
            done = np.concatenate([done, np.ones(len(s), dtype=np.float32)])
        self.agent.tables[level].store(states, goals, actions, rewards, next_states, done)
