"""RCVL, Reverse Curriculum Vicinity Learning (thesis §4.5, Algorithms 4-7), top to bottom:

- its configuration (Table A.2 and our options);
- ``VicinityProposer``, Algorithm 6: every state in the current target's vicinity is scored
  by the high-level Q(s, candidate, target) in one batched evaluation and the best is proposed;
  the SAC actor answers only when the vicinity is empty; after every episode the high-level
  states join the vicinity of the cells reached from them (Algorithm 5, ``VicinityMemory``);
- ``acquire_vicinity``, Algorithm 7: preliminary vicinity acquisition before training;
- ``value_estimated_targets``, §4.5.4's variant of the high level's targets;
- ``RCVL``: the goal-stack episode of Algorithm 4 (``goal_stack.py``) with these parts.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from subgoal.algorithms.goal_stack import GoalStackRunner
from subgoal.algorithms.hierarchical import HierarchicalAgent, HierarchyConfig, SubgoalMatch
from subgoal.algorithms.options import DecisionMode, acts_now, option
from subgoal.algorithms.proposers import actor_proposal, off_own_cells
from subgoal.hierarchy.episode import EpisodeContext, EpisodeRecord
from subgoal.hierarchy.learners import HierarchyLearners
from subgoal.hierarchy.lockstep import Episode, Read
from subgoal.hierarchy.low_run import LowLevel, LowLog
from subgoal.hierarchy.memory_paths import MemoryPaths
from subgoal.hierarchy.vicinity import VicinityMemory
from subgoal.learners.ddqn import DDQNConfig, GoalDDQN
from subgoal.learners.sac import GoalSAC, SACConfig
from subgoal.worlds.core import N_DIRS, World

CandidateQ = Literal["min", "q1", "mean"]
StepEstimate = Literal["low", "memory"]


# RCVL's defaults in a world longer than FourRooms-15x15: decisions of greedy episodes, then the
# low level's hindsight window and discount (these two change training).
LONG_WORLD: dict[str, Any] = {
    "agent.memory_search": "test",
    "agent.step_tiebreak_margin": 4.0,
    "agent.retry_loops": True,
    "agent.low_break_loops": True,
    "agent.her.window": 16,
    "agent.low.gamma": 0.98,
}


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
        step_estimate: How the step tiebreak estimates the walk from the state to a candidate, the
            long leg (the candidate is one run from the target): ``"low"``, the low level's value
            read as steps; ``"memory"``, ours, the shortest path through the vicinity memory with
            each of its one-run legs weighted by the low level's value (``MemoryPaths``), which
            stays accurate where one long read of the value is not (docs/fidelity.md, "The long
            leg of the step tiebreak").
        memory_search: Ours, not in the thesis: before the critic ranks them, keep only the
            candidates the vicinity memory itself leads to from the state in the fewest vicinity steps
            (a breadth-first search over which cells the agent's runs reached from which:
            ``VicinityMemory.steps_from``; all of them where it leads to none). In a maze the critic
            cannot rank a far target's candidates: 43% of its picks moved the backward chain away from
            the state (docs/fidelity.md, "Which vicinity candidate the critic ranks"). ``"never"``
            (Algorithm 6), ``"test"`` or ``"always"``.
        value_estimation: §4.5.4's variant: a tuple's target is Q(s, a, g) where the critic
            rates the detour above V(s, g), else the Monte-Carlo return.
        preliminary: Algorithm 7.
        subgoal_match: ``"cell"`` by default, by measurement (docs/fidelity.md, "When a subgoal is reached"): a
            subgoal counts as reached on its cell, whatever the direction. ``--preset thesis``
            and ``--preset original`` keep exact poses.
        low: As Table A.3, but learning at 1e-3 (Table A.3: 3e-4): on FourRooms-15x15 it halved
            the episodes to a 0.97 evaluation, and on three other worlds it kept test success
            and path lengths (docs/fidelity.md, "Learning rate"). ``--preset thesis`` and
            ``--preset original`` learn at 3e-4, as does a continuous world.
        high: As Table A.4, but learning at 1e-3 as ``low``; the critics take two gradient steps
            after every episode instead of the original's five (``updates_per_episode=2``: on
            FourRooms-15x15 as many episodes to a 0.97 evaluation, and on three other worlds the
            same tests), and the actor and value networks one on every fifth critic step
            (``policy_every=5``): RCVL consults the actor only for an empty vicinity
            (docs/fidelity.md, "High-level gradient steps in RCVL"). ``--preset thesis``,
            ``--preset original`` and a continuous world take five critic steps, ``--preset
            thesis`` and ``--preset original`` step the actor with every one.
    """

    low: DDQNConfig = field(default_factory=lambda: DDQNConfig(lr=1e-3))
    high: SACConfig = field(default_factory=lambda: SACConfig(updates_per_episode=2, policy_every=5, lr=1e-3))
    subgoal_match: SubgoalMatch = option("cell", legacy="pose", paper="pose")
    shortcut: DecisionMode = option("test", test_time=True, legacy="never", paper="never")
    retry_stuck: bool = option(True, test_time=True, legacy=False, paper=False)

    radius: int = 1
    symmetric: bool = False
    candidate_q: CandidateQ = option("min", paper="q1")
    exclude_current_cell: bool = option(True, paper=False)
    exclude_stack: bool = option(True, test_time=True, legacy=False, paper=False)
    step_tiebreak: DecisionMode = option("test", test_time=True, legacy="never", paper="never")
    step_tiebreak_margin: float = option(1.0, test_time=True)
    step_estimate: StepEstimate = option("low", test_time=True, legacy="low", experimental=True)
    memory_search: DecisionMode = option("never", test_time=True, legacy="never")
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


class VicinityProposer:
    """Algorithm 6: the best-valued state of the target's vicinity, the actor when it is empty.

    Args:
        world: The world.
        high: The high-level SAC, whose critics score candidates.
        low: The low-level DDQN, whose values the step tiebreak reads as steps.
        cfg: RCVL's options.
    """

    def __init__(self, world: World, high: GoalSAC, low: GoalDDQN, cfg: RCVLConfig):
        self.world, self.high, self.low, self.cfg = world, high, low, cfg
        self.vicinity = VicinityMemory(world)
        self.memory_paths = MemoryPaths(self.vicinity, lambda poses, goals: self.low.expected_steps(poses, goals))
        self._paths_key = (-1, -1)

    def propose(self, state: int, target: int, ctx: EpisodeContext) -> Episode[tuple[int, int]]:
        cfg = self.cfg
        candidates = self.vicinity.candidates(int(self.world.goal_cell(target)))
        excluded = {cell for s, cell in ctx.avoid if s == state}
        if cfg.exclude_current_cell:
            excluded.add(state // N_DIRS)
        if cfg.exclude_stack:
            excluded.update(int(self.world.goal_cell(entry)) for entry in ctx.stack)
        if excluded and len(candidates):
            cells, keep = candidates // N_DIRS, np.ones(len(candidates), dtype=bool)
            for cell in excluded:  # a handful of cells: np.isin's set machinery costs ~40 µs a call
                keep &= cells != cell
            candidates = candidates[keep]
        if len(candidates) == 0:  # an unknown vicinity: ask the actor; at test a wall proposal is not repeated
            return (yield from actor_proposal(self.high, state, target, ctx, lambda sg: sg < 0))
        if acts_now(cfg.memory_search, ctx.train):
            candidates = self._fewest_memory_steps(state, candidates)
        n = len(candidates)
        q = yield Read(self.high.q_values, (np.full(n, state), candidates, np.full(n, target)), (cfg.candidate_q,))
        if acts_now(cfg.step_tiebreak, ctx.train):
            near = candidates[q >= q.max() - cfg.step_tiebreak_margin]
            there = yield from self._steps_to(state, near)
            onwards = yield Read(self.low.expected_steps, (near, np.full(len(near), target)))
            best = int(near[int(np.argmin(there + onwards))])
        else:
            best = int(candidates[int(np.argmax(q))])  # ties: the lowest pose id
        return best, int(self.high.grid_ids([best])[0])

    def _steps_to(self, state: int, candidates: np.ndarray) -> Episode[np.ndarray]:
        """The step tiebreak's estimate of the walk from ``state`` to each candidate."""
        if self.cfg.step_estimate == "low":
            return (yield Read(self.low.expected_steps, (np.full(len(candidates), state), candidates)))
        key = (self.vicinity.revision, self.low.version)
        if key != self._paths_key:
            self.memory_paths.invalidate()
            self._paths_key = key
        steps = self.memory_paths.steps_from(state // N_DIRS)[candidates // N_DIRS]
        unknown = ~np.isfinite(steps)  # the memory does not lead there: the low level's own read
        if unknown.any():
            steps[unknown] = yield Read(
                self.low.expected_steps, (np.full(int(unknown.sum()), state), candidates[unknown])
            )
        return steps

    def _fewest_memory_steps(self, state: int, candidates: np.ndarray) -> np.ndarray:
        steps = self.vicinity.steps_from(state // N_DIRS)[candidates // N_DIRS]
        known = steps >= 0
        if not known.any():
            return candidates
        return candidates[known & (steps == steps[known].min())]

    def is_legal(self, state: int, subgoal: int, target: int, explore: bool) -> bool:
        return off_own_cells(self.world, state, subgoal, target)

    def observe(self, record: EpisodeRecord) -> None:
        """Algorithm 4 l. 36 (Algorithm 5): the episode's solution into the vicinity memory."""
        self.vicinity.add_solution(record.solution, self.cfg.radius, self.cfg.symmetric)

    def diagnostics(self) -> dict[str, float]:
        return {"vicinity_mean_size": self.vicinity.mean_size()}

    def state_dict(self) -> dict:
        return {"vicinity": self.vicinity.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        self.vicinity.load_state_dict(state["vicinity"])


def acquire_vicinity(
    cfg: RCVLConfig,
    world: World,
    low: LowLevel,
    learners: HierarchyLearners,
    vicinity: VicinityMemory,
    rngs: dict[str, np.random.Generator],
) -> int:
    """Algorithm 7: ``samples`` tasks, each walked ``repetitions`` low runs (round: back and forth;
    flat: always towards the goal), their ends into the vicinity memory and their transitions into
    the low replay. Returns the environment steps it took."""
    p = cfg.preliminary
    rng = rngs["explore"]
    env_steps = 0
    for i in range(p.samples):
        eps = cfg.epsilon(i)
        s, g = world.sample_start_goal(rngs["episodes"])
        solution, log = [s], LowLog()
        for _ in range(p.repetitions):
            run = low.run(s, g, world.max_steps, eps, rng)
            learners.reachable.add_run(run.poses)
            log.add(run, g)
            if not p.flat:
                g = s  # back and forth: the next run heads to where this one started
            s = run.poses[-1]
            solution.append(s)
        vicinity.add_solution(solution, cfg.radius, cfg.symmetric)
        learners.store_low(log.states, log.actions, log.nexts, log.goals)
        env_steps += log.steps
        if p.low_learning:
            learners.low.update(p.low_updates)
    return env_steps


def value_estimated_targets(high: GoalSAC, tuples: dict[str, np.ndarray], which: CandidateQ) -> np.ndarray:
    """§4.5.4: a tuple's target is Q(s, a, g) where the critic rates the detour above V(s, g), else
    its Monte-Carlo return."""
    q = high.q_values(tuples["state"], tuples["action"], tuples["goal"], which)
    v = high.state_value(tuples["state"], tuples["goal"])
    return np.where(v < q, q, tuples["reward"]).astype(np.float32)


class RCVL(HierarchicalAgent):
    """RCVL: the goal stack of Algorithm 4 with the vicinity proposer of Algorithm 6."""

    name = "rcvl"

    @classmethod
    def sized_defaults(cls, k: float) -> dict[str, Any]:
        """Beside the hierarchy's: in a long world the critic cannot rank a far target's candidates
        (greedy episodes follow the memory's closest ones, the low level's step estimates deciding),
        a greedy episode can go round a loop, and undiscounted low-level values of far hindsight goals
        grow without bound (docs/fidelity.md, "Which vicinity candidate the critic ranks" and the
        four sections after it). Measured on FourRooms-31x31 and braided
        21x21 mazes; the margin chosen on held-out draws."""
        return {**super().sized_defaults(k), **LONG_WORLD}

    @classmethod
    def continuous_defaults(cls) -> dict[str, Any]:
        """A continuous world keeps Tables A.3-A.4's learning rate, 3e-4, and the original's five
        high-level critic steps an episode: the grids' defaults were measured on grids only."""
        return {
            **super().continuous_defaults(),
            "agent.low.lr": 3e-4,
            "agent.high.lr": 3e-4,
            "agent.high.updates_per_episode": 5,
        }

    def __init__(self, world: World, cfg: RCVLConfig, seed: int):
        targets = functools.partial(value_estimated_targets, which=cfg.candidate_q) if cfg.value_estimation else None
        super().__init__(world, cfg, seed, high_targets=targets)
        self.compose(VicinityProposer(self.grid, self.learners.high, self.learners.low, cfg), GoalStackRunner)

    def prepare(self) -> int:
        """Preliminary vicinity acquisition (Algorithm 7); returns the environment steps it took."""
        if self.on_cells and self.cfg.preliminary.samples:
            raise ValueError(
                "preliminary vicinity acquisition runs on the grid worlds: agent.preliminary.samples must be 0"
            )
        return acquire_vicinity(self.cfg, self.world, self.low_level, self.learners, self.proposer.vicinity, self.rngs)
