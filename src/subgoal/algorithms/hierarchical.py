"""What the two-level agents (LRGP, RCRL, RCVL) share: their configuration, and an agent built
from parts.

An agent is its learners (``HierarchyLearners``: low DDQN, high SAC, reachability, relabelling),
its low level bound to a horizon (``LowLevel``), a proposer (how subgoals are chosen:
``proposers.ActorProposer`` or RCVL's ``VicinityProposer``) and an episode runner (the goal stack
of Algorithm 4, or RCRL's list of starting states). One training episode:

    start, goal <- a task of the world
    record <- runner.run(start, goal)          (Algorithm 4 l. 4-35, Algorithm 3 l. 4-37)
    learners.store(record)                     (l. 36-37: Monte-Carlo tuples, penalties, HER)
    proposer.observe(record)                   (l. 36: RCVL's vicinity, LRGP's allowed goals)
    learners.update()                          (l. 38)
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol

import numpy as np

from subgoal.algorithms.base import Algorithm, EpisodeStats, TestResults, Trace
from subgoal.algorithms.options import DecisionMode, check_choices, option
from subgoal.hierarchy.continuous_low import ContinuousLowLearner, ContinuousLowLevel, horizon_steps
from subgoal.hierarchy.episode import EpisodeContext, EpisodeRecord
from subgoal.hierarchy.learners import HierarchyLearners, HighReward, HighTargets
from subgoal.hierarchy.lockstep import Episode, alone, in_lock_step
from subgoal.hierarchy.low_run import HorizonUnit, LowLevel
from subgoal.hierarchy.reachability import ReachabilityIndex
from subgoal.hierarchy.relabel import MCVariant
from subgoal.learners.continuous_sac import ContinuousSACConfig
from subgoal.learners.ddqn import DDQNConfig
from subgoal.learners.her import HERConfig
from subgoal.learners.sac import SACConfig
from subgoal.learners.schedules import EpsilonConfig
from subgoal.worlds.core import GoalMode, World

SubgoalMatch = Literal["pose", "cell"]


THESIS_HIGH_HORIZON = 15  # Table A.2


@dataclass
class HierarchyConfig:
    """What every two-level agent shares. Defaults: thesis Tables A.1-A.4 unless noted.

    Attributes:
        low: The low-level DDQN (Table A.3's (128,)*4; the original code used (256, 256)).
        high: The high-level SAC (Table A.4).
        epsilon: Exploration of low actions and of the reachability test (Table A.3).
        her: Low-level hindsight relabelling over the whole episode (k = 1 'future').
        low_horizon: H_l (Table A.2: 4). On a continuous world in cells: a run may take twice the
            fewest primitive steps that carry the ball that many cell sides from rest.
        low_horizon_unit: ``"forward"`` (H_l forward moves, 2 H_l actions: the original code's
            meaning, our default) or ``"steps"`` (H_l primitive actions, the thesis's wording).
        high_horizon: H_h, the most proposals per episode and the penalty (Table A.2: 15).
        test_budget_factor: Ours, test only: a greedy episode may spend this many times H_h
            proposals (the thesis: 1). The backward chains of subgoals of a long world, and of any
            world early in training, need more proposals at test than the H_h that training's
            penalty is sized with (docs/fidelity.md, "Proposals in a greedy episode").
        mc_variant: ``"thesis"`` (§4.3.3's worked example) or ``"original"`` (no tuples for goals
            one run away).
        high_reward: What a high-level tuple costs: ``"runs"``, minus the number of low runs
            between state and goal (thesis §4.3.3), or ``"steps"``, minus the primitive steps they
            took (ours: the high level then optimises path length directly). Penalties are -H_h
            runs or -max_steps steps.
        high_step_cost: Ours, with ``high_reward: runs``: every primitive step a tuple's runs took
            adds this many runs to its cost (and max_steps times it to the penalty), so that among
            plans of as many runs the critics themselves prefer the shorter (0: the thesis).
        high_max_tuples: Ours: at most this many of an episode's Monte-Carlo tuples go into the high
            replay, drawn uniformly (0: all of them, the thesis). A chain of n states gives about
            n^3 / 6 tuples: a wandering 90-run episode in a maze 120,000, so that the replay of a
            million held only its last few episodes.
        subgoal_match: When a subgoal counts as reached: ``"pose"``, the exact 3-D state (thesis,
            original), or ``"cell"``, any direction on its cell (ours: a waypoint's direction costs
            turns that the path does not need). The episode's goal always needs its exact pose.
        low_learning: Whether the low level learns during training (thesis §5.2.2: always).
        goal_mode: ``"pose"`` (3-D goals, the thesis) or ``"position"`` (the original LRGP).
        shortcut: Ours, not in the thesis, goal stack only: before each decision, target the deepest
            goal-stack entry already reachable in one run and drop the subgoals above it.
            ``"never"`` (the thesis), ``"test"`` (greedy episodes only) or ``"always"``.
        retry_stuck: Ours, test only, goal stack only: a greedy low run that ends where it began
            marks its target unreachable from there (a subgoal is dropped, the goal gets a subgoal
            in front of it; an actor proposer perturbs its next proposal) instead of failing the
            episode. Proposals stay bounded by H_h and steps by the world's limit. Off: the thesis.
        retry_loops: Ours, test only, goal stack only: a greedy run after which the state and the
            goal stack are as they once were before in the episode marks its target unreachable from
            its start, as ``retry_stuck`` does. A greedy episode is deterministic: it would otherwise
            go round the same loop until the proposals or the steps are spent. Off: the thesis.
        low_break_loops: Ours, test only: a greedy low run back on a pose it has stood on takes the
            best action it has not yet taken from there in this run (``LowLevel``). Off: the thesis.
        low_continuous: Ours: the low level on a continuous world, goal-conditioned SAC with
            continuous actions (``low`` is the grid's DDQN).
    """

    low: DDQNConfig = field(default_factory=DDQNConfig)
    high: SACConfig = field(default_factory=SACConfig)
    epsilon: EpsilonConfig = field(default_factory=EpsilonConfig)
    her: HERConfig = field(default_factory=HERConfig)
    low_horizon: int = 4
    low_horizon_unit: HorizonUnit = "forward"
    high_horizon: int = 15
    test_budget_factor: int = option(2, test_time=True, legacy=1, paper=1)
    mc_variant: MCVariant = "thesis"
    high_reward: HighReward = "runs"
    high_step_cost: float = option(0.0, experimental=True)
    high_max_tuples: int = option(0, experimental=True)
    subgoal_match: SubgoalMatch = option("pose", paper="pose")
    low_learning: bool = True
    goal_mode: GoalMode = "pose"
    shortcut: DecisionMode = option("never", test_time=True, legacy="never", paper="never")
    retry_stuck: bool = option(False, test_time=True, legacy=False, paper=False)
    retry_loops: bool = option(False, test_time=True, legacy=False, paper=False)
    low_break_loops: bool = option(False, test_time=True, legacy=False, paper=False)
    low_continuous: ContinuousSACConfig = field(default_factory=ContinuousSACConfig)

    def validate(self) -> None:
        self.low.validate("low.")
        self.low_continuous.validate("low_continuous.")
        self.high.validate("high.")
        self.epsilon.validate()
        self.her.validate()
        if self.low_horizon <= 0 or self.high_horizon <= 0:
            raise ValueError(
                f"low_horizon and high_horizon must be positive, got {self.low_horizon}, {self.high_horizon}"
            )
        if self.test_budget_factor < 1:
            raise ValueError(f"test_budget_factor must be at least 1, got {self.test_budget_factor}")
        if self.high_step_cost < 0 or (self.high_step_cost and self.high_reward != "runs"):
            raise ValueError(
                f"high_step_cost must be >= 0, and 0 unless high_reward is runs; got {self.high_step_cost}"
            )
        if self.high_max_tuples < 0:
            raise ValueError(f"high_max_tuples must be >= 0 (0: all), got {self.high_max_tuples}")
        check_choices(self)

    def proposal_budget(self, train: bool) -> int:
        """The most proposals of one episode: H_h, at test times ``test_budget_factor``."""
        return self.high_horizon if train else self.high_horizon * self.test_budget_factor


class Proposer(Protocol):
    """How an agent chooses subgoals (or RCRL's starting states)."""

    def propose(self, state: int, target: int, ctx: EpisodeContext) -> tuple[int, int] | Episode[tuple[int, int]]:
        """``(subgoal id or -1 on a wall, grid action id)`` for ``target`` from ``state``; or a
        generator of the network reads it needs that returns it (``lockstep.py``)."""

    def is_legal(self, state: int, subgoal: int, target: int, explore: bool) -> bool:
        """Whether a training proposal stands (else it is penalised); ``explore`` is an epsilon draw
        that may override a proposer's own filter."""

    def observe(self, record: EpisodeRecord) -> None:
        """Learn from a finished training episode."""

    def diagnostics(self) -> dict[str, float]: ...

    def state_dict(self) -> dict: ...

    def load_state_dict(self, state: dict) -> None: ...


class EpisodeRunner(ABC):
    """One episode's shape: how proposals and low runs alternate.

    Args:
        world: The world.
        low: The low level, bound to its horizon.
        reachable: The is_reachable of Algorithms 3 and 4, grown from every training run.
        proposer: Where subgoals (or starting states) come from.
        cfg: The agent's configuration (H_h and the runner's own options).
        rng: The agent's exploration stream.
    """

    def __init__(
        self,
        world: World,
        low: LowLevel,
        reachable: ReachabilityIndex,
        proposer: Proposer,
        cfg: HierarchyConfig,
        rng: np.random.Generator,
    ):
        self.world, self.low, self.reachable, self.proposer, self.cfg, self.rng = (
            world,
            low,
            reachable,
            proposer,
            cfg,
            rng,
        )

    def run(
        self, start: int, goal: int, eps: float, train: bool, record_frames: bool = False, test_rng=None
    ) -> EpisodeRecord:
        """One episode from ``start`` to goal id ``goal`` (greedy unless ``train``); ``test_rng`` is the
        episode's random stream at test."""
        return alone(self.episode(start, goal, eps, train, record_frames, test_rng))

    @abstractmethod
    def episode(
        self, start: int, goal: int, eps: float, train: bool, record_frames: bool = False, test_rng=None
    ) -> Episode[EpisodeRecord]:
        """``run``'s episode as a generator of its network reads (``lockstep.py``)."""


class HierarchicalAgent(Algorithm):
    """A two-level agent from its parts. Subclasses choose their proposer and episode runner with
    ``compose`` after this constructor.

    Args:
        world: The world.
        cfg: Its ``HierarchyConfig`` (or a subclass).
        seed: The one seed of the agent.
        high_targets: Replaces the Monte-Carlo returns as the high level's targets.
    """

    hierarchical = True
    update_process = True
    kinds = ("grid", "continuous")

    @classmethod
    def continuous_defaults(cls) -> dict[str, Any]:
        """Four hindsight goals a transition, as flat SAC+HER's (the HER paper's k)."""
        return {"agent.her.relabels": 4}

    @classmethod
    def sized_defaults(cls, k: float) -> dict[str, Any]:
        """H_h proposals cover k times the path (Table A.2: 15)."""
        return {"agent.high_horizon": math.ceil(THESIS_HIGH_HORIZON * k)}

    state_version = 2  # 2: twin critics stored as one ensemble

    proposer: Proposer
    runner: EpisodeRunner

    def __init__(self, world: World, cfg: HierarchyConfig, seed: int, high_targets: HighTargets | None = None):
        super().__init__(world, cfg, seed)
        self.on_cells = getattr(world, "continuous", False)
        # What the levels above the low one see: the world, or a continuous world's grid of cells.
        # (every state of the grid of cells faces direction 0: a pose goal is its cell's)
        self.grid = World(world.layout, cfg.goal_mode, world.max_steps) if self.on_cells else world
        low_learner = (
            ContinuousLowLearner(world, self.grid, cfg.low_continuous, cfg.her, self.rngs) if self.on_cells else None
        )
        self.learners = HierarchyLearners(
            self.grid,
            cfg.low,
            cfg.high,
            cfg.her,
            cfg.mc_variant,
            cfg.high_reward,
            cfg.high_horizon,
            cfg.low_learning,
            self.rngs,
            high_targets,
            cfg.high_step_cost,
            cfg.high_max_tuples,
            low_learner,
        )
        if self.on_cells:
            horizon = horizon_steps(world, cfg.low_horizon)
            self.low_level = ContinuousLowLevel(world, self.grid, self.learners.low, horizon)
        else:
            self.low_level = LowLevel(world, self.learners.low, cfg.low_horizon, cfg.low_horizon_unit)

    def compose(self, proposer: Proposer, runner: type[EpisodeRunner]) -> None:
        """The agent's proposer, and its episode runner bound to the shared parts."""
        self.proposer = proposer
        self.runner = runner(
            self.grid, self.low_level, self.learners.reachable, proposer, self.cfg, self.rngs["explore"]
        )

    def _task(self, start, goal) -> tuple[int, int]:
        """An episode's start pose and goal id; on a continuous world the ball is put at its start."""
        if self.on_cells:
            return self.low_level.begin(start, goal)
        return int(start), int(goal)

    def train_episode(self, episode: int) -> EpisodeStats:
        start, goal = self._task(*self.world.sample_start_goal(self.rngs["episodes"]))
        record = self.runner.run(start, goal, self.cfg.epsilon(episode), train=True)
        self.learners.store(record)
        self.proposer.observe(record)
        low_loss, high_loss = self.learners.update()
        return EpisodeStats(
            success=record.success,
            steps=record.steps,
            extra={"loss": low_loss, "high_loss": high_loss, "subgoals": record.proposals},
        )

    def exploration(self, episode: int) -> float:
        return self.cfg.epsilon(episode)

    def test(self, starts: np.ndarray, goals: np.ndarray, rng: np.random.Generator) -> TestResults:
        """Greedy episodes, each with its own stream spawned from ``rng`` (LRGP's noisy re-proposals),
        so that an episode's draws do not depend on the others'. On a grid they run in lock step,
        their network reads in shared calls; a continuous world's, one at a time on its one simulation."""
        streams = rng.spawn(len(starts))
        if self.on_cells:
            records = [
                self.runner.run(*self._task(s, g), 0.0, train=False, test_rng=r)
                for s, g, r in zip(starts, goals, streams)
            ]
        else:
            records = in_lock_step(
                [
                    self.runner.episode(int(s), int(g), 0.0, train=False, test_rng=r)
                    for s, g, r in zip(starts, goals, streams)
                ]
            )
            # rows read in batches round unlike a training step's single rows: training never acts on them
            self.learners.low.forget_q()
        return TestResults(
            steps=np.array([r.steps for r in records]),
            success=np.array([r.success for r in records]),
            failure=np.array([r.failure for r in records]),
            subgoals=np.array([min(r.proposals, self.cfg.proposal_budget(train=False)) for r in records]),
            low_runs=sum(r.low_runs for r in records),
            low_successes=sum(r.low_successes for r in records),
        )

    def trace(self, start, goal, rng: np.random.Generator) -> Trace:
        start_id, goal_id = self._task(start, goal)
        record = self.runner.run(start_id, goal_id, 0.0, train=False, record_frames=True, test_rng=rng)
        poses = [p for p, _ in record.frames]
        stacks = [st for _, st in record.frames]
        trace = Trace(goal=goal_id, poses=poses, stacks=stacks, success=record.success, solution=record.solution)
        if self.on_cells:
            trace.positions, trace.goal_position = np.asarray(self.low_level.positions), np.asarray(goal)
        return trace

    def diagnostics(self) -> dict[str, float]:
        return {**self.learners.diagnostics(), **self.proposer.diagnostics()}

    def start_update_process(self, threads: int) -> None:
        self.learners.start_update_process(threads)

    def close(self) -> None:
        self.learners.close()

    def learner_state(self) -> dict:
        return {**self.learners.state_dict(), **self.proposer.state_dict()}

    def load_learner_state(self, state: dict) -> None:
        self.learners.load_state_dict(state)
        self.proposer.load_state_dict(state)
