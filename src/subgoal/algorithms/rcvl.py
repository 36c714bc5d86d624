"""RCVL, Reverse Curriculum Vicinity Learning (thesis §4.5, Algorithms 4-7).

The goal-stack hierarchy of ``goal_stack.py`` (Algorithm 4) with:

- a vicinity memory: after every episode the high-level states join the
  vicinity of the cells reached from them (Algorithm 5, ``VicinityMemory``);
- subgoal choice by value (Algorithm 6): every state in the current target's
  vicinity is scored by the high-level Q(s, candidate, target) in one batched
  evaluation and the best is proposed; the SAC actor answers only when the
  vicinity is empty (sampled in training, deterministic at test);
- optional preliminary vicinity acquisition before training (Algorithm 7);
- optional value-estimation targets for the high level (§4.5.4).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from subgoal.algorithms.goal_stack import EpisodeRecord, GoalStackHierarchy, HierarchyConfig, SubgoalMatch, acts_now
from subgoal.algorithms.options import DecisionMode, option
from subgoal.hierarchy.low_run import LowLog, run_low
from subgoal.hierarchy.vicinity import VicinityMemory
from subgoal.learners.sac import SACConfig
from subgoal.worlds.core import N_DIRS, World

CandidateQ = Literal["min", "q1", "mean"]


@dataclass
class PreliminaryConfig:
    """Preliminary vicinity acquisition (Algorithm 7; Table A.2, §5.2.2-5.3.3).

    Attributes:
        samples: Episodes of acquisition before training (Table A.2: 0).
        repetitions: Low runs per sample (Table A.2: 5).
        flat: Keep the goal for every repetition ("flat") instead of turning back to the
            previous run's start ("round", back and forth; Table A.2: round).
        low_learning: Whether the low level learns during acquisition (§5.2.2: yes).
        low_updates: Low gradient steps per sample (the original: 3).
    """

    samples: int = 0
    repetitions: int = 5
    flat: bool = False
    low_learning: bool = True
    low_updates: int = 3

    def validate(self) -> None:
        if self.samples < 0 or self.repetitions <= 0 or self.low_updates < 0:
            raise ValueError("preliminary.samples and low_updates must be >= 0, repetitions > 0")


@dataclass
class RCVLConfig(HierarchyConfig):
    """RCVL. Defaults: thesis Table A.2 unless noted.

    Attributes:
        radius: Vicinity radius in low runs (Table A.2: 1).
        symmetric: Symmetric vicinity collection (Table A.2: no).
        candidate_q: Which critic scores candidates: ``"min"`` of the twins (ours), ``"q1"``
            (a single critic, as the original).
        exclude_current_cell: Leave candidates on the current state's cell out of the argmax
            (they would be penalised); the original proposed them and was penalised again
            and again until exploration broke the loop.
        exclude_stack: Ours: leave candidates on the cell of any goal-stack entry out too, in
            training and test; proposing one only closes a cycle that ends when the H_h
            proposals are spent (the thesis and the original allow it).
        shortcut, retry_stuck: See ``HierarchyConfig``; on for RCVL by default (test time only),
            off in ``--preset thesis`` and ``--preset original``.
        step_tiebreak: Ours, not in the thesis: among the candidates whose Q lies within
            ``step_tiebreak_margin`` of the best, take the one through which the low level expects
            the fewest steps, from the state to the candidate and on to the target (its own greedy
            values, read as steps). With the thesis's cost in runs, candidates an equal number of
            runs away tie however long their walks, and the argmax took any of them: the excess
            path of RCVL was all in this choice, its low runs walk their legs within 0.01 steps
            of the optimum (docs/fidelity.md). ``"never"`` (Algorithm 6), ``"test"`` (greedy
            episodes only) or ``"always"``.
        step_tiebreak_margin: How far below the best Q a candidate may be and still compete on
            steps, in the critic's units (runs by default).
        value_estimation: §4.5.4's variant: a tuple's target is Q(s, a, g) where the critic
            rates the detour above V(s, g), else the Monte-Carlo return.
        preliminary: Algorithm 7.
        subgoal_match: ``"cell"`` by default, by measurement (docs/fidelity.md row 16c): a
            subgoal counts as reached on its cell, whatever the direction. ``--preset thesis``
            and ``--preset original`` keep exact poses.
        high: As Table A.4, but the actor and value networks take one gradient step per
            episode instead of five (``policy_every=5``): RCVL consults the actor only for an
            empty vicinity, and those steps were most of the training time (docs/fidelity.md
            row 15). ``--preset thesis`` and ``--preset original`` step them with every critic step.
    """

    high: SACConfig = field(default_factory=lambda: SACConfig(policy_every=5))
    subgoal_match: SubgoalMatch = option("cell", paper="pose")
    shortcut: DecisionMode = option("test", test_time=True, legacy="never", paper="never")
    retry_stuck: bool = option(True, test_time=True, legacy=False, paper=False)

    radius: int = 1
    symmetric: bool = False
    candidate_q: CandidateQ = option("min", paper="q1")
    exclude_current_cell: bool = option(True, paper=False)
    exclude_stack: bool = option(True, test_time=True, legacy=False, paper=False)
    step_tiebreak: DecisionMode = option("test", test_time=True, legacy="never", paper="never")
    step_tiebreak_margin: float = option(1.0, test_time=True)
    value_estimation: bool = False
    preliminary: PreliminaryConfig = field(default_factory=PreliminaryConfig)

    def validate(self) -> None:
        super().validate()
        self.preliminary.validate()
        if self.radius <= 0:
            raise ValueError(f"radius must be positive, got {self.radius}")
        if self.step_tiebreak_margin < 0:
            raise ValueError(f"step_tiebreak_margin must be >= 0, got {self.step_tiebreak_margin}")
        if self.step_tiebreak != "never" and self.low.gamma == 0:
            raise ValueError("step_tiebreak reads the low level's values as steps: it needs low.gamma > 0")
        if self.goal_mode != "pose":
            raise ValueError("RCVL proposes 3-D states: goal_mode must be 'pose'")


class RCVL(GoalStackHierarchy):
    name = "rcvl"

    def __init__(self, world: World, cfg: RCVLConfig, seed: int):
        super().__init__(world, cfg, seed)
        self.vicinity = VicinityMemory(world)

    # Algorithm 6 -----------------------------------------------------------------------
    def propose(self, state, target, train, memo):
        candidates = self.vicinity.candidates(self._cell(target))
        excluded = {cell for s, cell in memo["avoid"] if s == state}
        if self.cfg.exclude_current_cell:
            excluded.add(state // N_DIRS)
        if self.cfg.exclude_stack:
            excluded.update(self._cell(entry) for entry in memo["stack"])
        if excluded and len(candidates):
            candidates = candidates[~np.isin(candidates // N_DIRS, list(excluded))]
        if len(candidates) == 0:  # an unknown vicinity: ask the actor; at test a wall proposal is not repeated
            return self.actor_proposal(state, target, train, memo, lambda sg: sg < 0)
        n = len(candidates)
        q = self.high.q_values(np.full(n, state), candidates, np.full(n, target), self.cfg.candidate_q)
        if acts_now(self.cfg.step_tiebreak, train):
            near = candidates[q >= q.max() - self.cfg.step_tiebreak_margin]
            m = len(near)
            steps = self.low.expected_steps(np.full(m, state), near) + self.low.expected_steps(near, np.full(m, target))
            best = int(near[int(np.argmin(steps))])
        else:
            best = int(candidates[int(np.argmax(q))])  # ties: the lowest pose id
        return best, int(self.high.grid_ids([best])[0])

    # Algorithm 4 l. 36 and §4.5.4 -------------------------------------------------------
    def end_of_episode(self, record: EpisodeRecord) -> None:
        self.vicinity.add_solution(record.solution, self.cfg.radius, self.cfg.symmetric)
        super().end_of_episode(record)

    def high_rewards(self, tuples):
        if not self.cfg.value_estimation:
            return tuples["reward"]
        q = self.high.q_values(tuples["state"], tuples["action"], tuples["goal"], self.cfg.candidate_q)
        v = self.high.state_value(tuples["state"], tuples["goal"])
        return np.where(v < q, q, tuples["reward"]).astype(np.float32)

    # Algorithm 7 ---------------------------------------------------------------------------
    def prepare(self) -> int:
        """Preliminary vicinity acquisition; returns the environment steps it took."""
        p, cfg, world = self.cfg.preliminary, self.cfg, self.world
        rng = self.rngs["explore"]
        env_steps = 0
        for i in range(p.samples):
            eps = cfg.epsilon(i)
            s, g = world.sample_start_goal(self.rngs["episodes"])
            solution, log = [s], LowLog()
            for _ in range(p.repetitions):
                run = run_low(
                    world,
                    self.low,
                    s,
                    g,
                    cfg.low_horizon,
                    cfg.low_horizon_unit,
                    world.max_steps,
                    eps,
                    rng,
                    self._goal_of,
                )
                self.reachable.add_run(run.poses)
                log.add(run, g)
                if not p.flat:
                    g = s  # back and forth: the next run heads to where this one started
                s = run.poses[-1]
                solution.append(s)
            self.vicinity.add_solution(solution, cfg.radius, cfg.symmetric)
            self.store_low(log.states, log.actions, log.nexts, log.goals)
            env_steps += log.steps
            if p.low_learning:
                self.low.update(p.low_updates)
        return env_steps

    def diagnostics(self):
        return {**super().diagnostics(), "vicinity_mean_size": self.vicinity.mean_size()}

    def learner_state(self):
        return {**super().learner_state(), "vicinity": self.vicinity.state_dict()}

    def load_learner_state(self, state):
        super().load_learner_state(state)
        self.vicinity.load_state_dict(state["vicinity"])
