"""The two-level goal-stack hierarchy shared by LRGP and RCVL (thesis Algorithm 4).

One episode, top to bottom (line numbers of Algorithm 4):

    s <- start; solution <- [s]; goal_stack <- [g]                           (4-7)
    loop:
        [shortcut: drop the entries above the deepest one reachable now]   (ours)
        target <- goal_stack[-1]                                            (9)
        if not (is_reachable(s, target) or explore with prob. epsilon):      (10-11)
            if more than H_h proposals: fail ("proposals")                  (12-13)
            subgoal <- propose(s, target)                                   (15, Alg. 6 / LRGP)
            illegal (on the cell of s or target, or not allowed)? store a
                penalty of -H_h; else push it                               (16-17)
        else:
            low run from s towards target (H_l budget)                      (19-29)
            [retry_stuck, test: a run that went nowhere marks its target
                unreachable from s and drops it if it is a subgoal]         (ours)
            solution.append(s); is_reachable gets the run's pairs           (30)
            pop every stack entry the run's end achieves                    (25-26)
            stack empty: success; world time-out: fail                      (31-33)
    after the episode: vicinity update (RCVL), Monte-Carlo tuples of the
    chain, hindsight relabelling of all low transitions, updates           (36-38)

Subclasses define ``propose`` and may extend ``end_of_episode``.
"""

from __future__ import annotations

from abc import abstractmethod
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from subgoal.algorithms.base import PROPOSALS, STUCK, SUCCESS, TIMEOUT, Algorithm, EpisodeStats, TestResults, Trace
from subgoal.algorithms.options import DecisionMode, check_choices, option
from subgoal.hierarchy.low_run import HorizonUnit, LowLog, run_low
from subgoal.hierarchy.reachability import ReachabilityIndex
from subgoal.hierarchy.relabel import MCVariant, mc_tuples
from subgoal.learners.ddqn import DDQNConfig, GoalDDQN, no_update
from subgoal.learners.her import HERConfig, future_relabel
from subgoal.learners.sac import GoalSAC, SACConfig
from subgoal.learners.schedules import EpsilonConfig
from subgoal.worlds.core import N_DIRS, GoalMode, World

HighReward = Literal["runs", "steps"]
SubgoalMatch = Literal["pose", "cell"]


def acts_now(mode: DecisionMode, train: bool) -> bool:
    """Whether a ``DecisionMode`` option acts in a training (or else greedy) episode."""
    return mode == "always" or (mode == "test" and not train)


@dataclass
class HierarchyConfig:
    """What every goal-stack hierarchy shares. Defaults: thesis Tables A.1-A.4 unless noted.

    Attributes:
        low: The low-level DDQN (Table A.3's (128,)*4; the original code used (256, 256)).
        high: The high-level SAC (Table A.4).
        epsilon: Exploration of low actions and of the reachability test (Table A.3).
        her: Low-level hindsight relabelling over the whole episode (k = 1 'future').
        low_horizon: H_l (Table A.2: 4).
        low_horizon_unit: ``"forward"`` (H_l forward moves, 2 H_l actions: the original code's
            meaning, our default) or ``"steps"`` (H_l primitive actions, the thesis's wording).
        high_horizon: H_h, the most proposals per episode and the penalty (Table A.2: 15).
        mc_variant: ``"thesis"`` (§4.3.3's worked example) or ``"original"`` (no tuples for goals
            one run away).
        high_reward: What a high-level tuple costs: ``"runs"``, minus the number of low runs
            between state and goal (thesis §4.3.3), or ``"steps"``, minus the primitive steps they
            took (ours: the high level then optimises path length directly). Penalties are -H_h
            runs or -max_steps steps.
        subgoal_match: When a subgoal counts as reached: ``"pose"``, the exact 3-D state (thesis,
            original), or ``"cell"``, any direction on its cell (ours: a waypoint's direction costs
            turns that the path does not need). The episode's goal always needs its exact pose.
        low_learning: Whether the low level learns during training (thesis §5.2.2: always).
        goal_mode: ``"pose"`` (3-D goals, the thesis) or ``"position"`` (the original LRGP).
        shortcut: Ours, not in the thesis: before each decision, target the deepest goal-stack
            entry already reachable in one run and drop the subgoals above it. ``"never"`` (the
            thesis), ``"test"`` (greedy episodes only) or ``"always"``.
        retry_stuck: Ours, test only: a greedy low run that ends where it began marks its target
            unreachable from there (a subgoal is dropped, the goal gets a subgoal in front of
            it; an actor proposer perturbs its next proposal) instead of failing the episode.
            Proposals stay bounded by H_h and steps by the world's limit. Off: the thesis.
    """

    low: DDQNConfig = field(default_factory=DDQNConfig)
    high: SACConfig = field(default_factory=SACConfig)
    epsilon: EpsilonConfig = field(default_factory=EpsilonConfig)
    her: HERConfig = field(default_factory=HERConfig)
    low_horizon: int = 4
    low_horizon_unit: HorizonUnit = "forward"
    high_horizon: int = 15
    mc_variant: MCVariant = "thesis"
    high_reward: HighReward = "runs"
    subgoal_match: SubgoalMatch = option("pose", paper="pose")
    low_learning: bool = True
    goal_mode: GoalMode = "pose"
    shortcut: DecisionMode = option("never", test_time=True, legacy="never", paper="never")
    retry_stuck: bool = option(False, test_time=True, legacy=False, paper=False)

    def validate(self) -> None:
        self.low.validate("low.")
        self.high.validate("high.")
        self.epsilon.validate()
        self.her.validate()
        if self.low_horizon <= 0 or self.high_horizon <= 0:
            raise ValueError(
                f"low_horizon and high_horizon must be positive, got {self.low_horizon}, {self.high_horizon}"
            )
        check_choices(self)


@dataclass
class HighChain:
    """High-level states visited in sequence and the cumulative primitive steps at each.

    ``starts`` (one per run), when given, are the states the runs began from, for chains whose
    runs do not join end to start (RCRL's repositioning); by default run k starts at state k.
    """

    states: list[int]
    costs: list[int]
    starts: list[int] | None = None


@dataclass
class EpisodeRecord:
    """What one hierarchical episode did, for learning and for the logs."""

    success: bool
    failure: str
    steps: int
    proposals: int
    low_runs: int
    low_successes: int
    solution: list[int]  # start, then the end of every low run (Alg. 4 l. 30)
    chains: list[HighChain]  # the high-level steps to relabel (Algorithm 4: one chain per episode)
    low_states: list[int]
    low_actions: list[int]
    low_next: list[int]
    low_goals: list[int]
    penalties: list[tuple[int, int, int]]  # (state, subgoal, target) of illegal proposals
    frames: list[tuple[int, list[int]]] | None = None
    low_pieces: list[int] | None = None  # where continuous pieces of low transitions begin (RCRL)


class GoalStackHierarchy(Algorithm):
    """High-level SAC proposing subgoals onto a goal stack; goal-conditioned DDQN walking them."""

    hierarchical = True
    update_process = True
    state_version = 2  # 2: twin critics stored as one ensemble

    def __init__(self, world: World, cfg: HierarchyConfig, seed: int):
        super().__init__(world, cfg, seed)
        self.low = GoalDDQN(world, cfg.low, self.rngs["replay"])
        self.high = GoalSAC(world, cfg.high, self.rngs["high"])
        self.reachable = ReachabilityIndex(world)
        self._goal_of = world.goal_of_pose(np.arange(world.n_poses)).tolist()
        self._cell_of = (np.arange(world.n_poses) // N_DIRS).tolist()

    def _reached(self, pose: int, entry: int, final: bool) -> bool:
        """Whether ``pose`` reaches a stack entry: the goal exactly, a subgoal as ``subgoal_match`` says."""
        if final or self.cfg.subgoal_match == "pose":
            return self._goal_of[pose] == entry
        return self._cell_of[pose] == self._cell(entry)

    # --- the subclass's part ---------------------------------------------------------------
    @abstractmethod
    def propose(self, state: int, target: int, train: bool, memo: dict) -> tuple[int, int]:
        """``(subgoal id or -1 on a wall, grid action id)`` for ``target`` from ``state``.

        ``memo`` lives for one episode (e.g. LRGP's noisy re-proposal); at test time
        ``memo["rng"]`` is the evaluation's random stream."""

    @staticmethod
    def episode_memo(stack: list[int], test_rng=None) -> dict:
        """What one episode's decisions share: the goal stack, the evaluation's random stream, and the
        (state, cell) pairs a greedy run failed to move towards (``retry_stuck``)."""
        return {"rng": test_rng, "stack": stack, "avoid": set()}

    def actor_proposal(self, state: int, target: int, train: bool, memo: dict, refused) -> tuple[int, int]:
        """The SAC actor's proposal: sampled in training, deterministic at test. At test, after a
        proposal ``refused(subgoal)`` rejects, the next one is perturbed by integer offsets in
        {-1, 0, 1} drawn from the evaluation's stream (LRGP's remedy) instead of repeating it."""
        noise = None
        if not train and memo.pop("refused", False):
            noise = memo["rng"].integers(-1, 2, size=self.high.n_act)
        subgoal, action = self.high.propose(state, target, deterministic=not train, noise=noise)
        if not train and refused(subgoal):
            memo["refused"] = True
        return subgoal, action

    def is_legal(self, state: int, subgoal: int, target: int, explore: bool) -> bool:
        """Thesis §4.3.3: a proposal on the cell of the current state or target is worthless.

        ``explore`` is an epsilon draw for subclasses whose legality can be explored past."""
        return subgoal >= 0 and self._cell(subgoal) not in (self._cell(target), state // N_DIRS)

    def _cell(self, goal: int) -> int:
        return int(self.world.goal_cell(goal))

    def _one_run_away(self, state: int, target: int, memo: dict) -> bool:
        """Algorithm 4 l. 10's is_reachable, less the targets a greedy run from ``state`` failed to move towards."""
        avoid = memo["avoid"]  # empty in training: no cell lookup on the hot path
        return self.reachable.contains(state, target) and not (avoid and (state, self._cell(target)) in avoid)

    def _take_shortcut(self, state: int, stack: list[int], memo: dict) -> None:
        for depth in range(len(stack) - 1):
            if self._one_run_away(state, stack[depth], memo):
                del stack[depth + 1 :]
                return

    def high_rewards(self, tuples: dict[str, np.ndarray]) -> np.ndarray:
        """The high-level targets of Monte-Carlo tuples: the observed returns."""
        return tuples["reward"]

    def end_of_episode(self, record: EpisodeRecord) -> None:
        """Algorithm 4 l. 36-37: relabel the episode into the replay buffers."""
        cfg = self.cfg
        g_of = self.world.goal_of_pose
        for chain in record.chains:
            costs = chain.costs if cfg.high_reward == "steps" else None
            tuples = mc_tuples(chain.states, cfg.mc_variant, costs, chain.starts)
            if tuples is None:
                continue
            self.high.store(
                tuples["state"],
                self.high.grid_ids(g_of(tuples["action"])),
                self.high_rewards(tuples),
                tuples["next_state"],
                g_of(tuples["goal"]),
                tuples["done"],
            )
        if record.penalties:
            s, a, t = (np.array(x, dtype=np.int64) for x in zip(*record.penalties))
            penalty = -float(self.world.max_steps if cfg.high_reward == "steps" else cfg.high_horizon)
            self.high.store(s, a, np.full(len(s), penalty, np.float32), s, t, np.ones(len(s), bool))
        pieces = record.low_pieces or [0]
        for lo, hi in zip(pieces, pieces[1:] + [len(record.low_states)]):
            self.store_low(
                record.low_states[lo:hi], record.low_actions[lo:hi], record.low_next[lo:hi], record.low_goals[lo:hi]
            )

    def store_low(self, states, actions, nexts, goals) -> None:
        """Low transitions of one episode (or acquisition sample) and their hindsight copies."""
        if not states:
            return
        states, nexts = np.asarray(states, np.int32), np.asarray(nexts, np.int32)
        actions, goals = np.asarray(actions, np.int8), np.asarray(goals, np.int32)
        next_goal = self.world.goal_of_pose(nexts.astype(np.int64))
        done = next_goal == goals
        self.low.store(states, actions, done - 1.0, nexts, goals, done)
        her = future_relabel(next_goal, done, self.cfg.her, self.rngs["explore"])
        if her is not None:
            i = her["index"]
            self.low.store(states[i], actions[i], her["reward"], nexts[i], her["goal"], her["done"])

    # --- Algorithm 4 ---------------------------------------------------------------------------
    def run_episode(
        self, start: int, goal: int, eps: float, train: bool, record_frames: bool = False, test_rng=None
    ) -> EpisodeRecord:
        cfg, world = self.cfg, self.world
        rng = self.rngs["explore"] if train else None
        s = start
        solution, chain, chain_steps = [s], [s], [0]  # l. 6
        stack = [goal]  # l. 7
        proposals = 0
        log, penalties = LowLog(), []
        frames = [(s, [])] if record_frames else None
        memo = self.episode_memo(stack, test_rng)
        shortcut = acts_now(cfg.shortcut, train)
        failure = SUCCESS
        while True:
            if shortcut:
                self._take_shortcut(s, stack, memo)
            target = stack[-1]  # l. 9
            explore = train and rng.random() < eps
            if not (self._one_run_away(s, target, memo) or explore):  # l. 10-11
                proposals += 1
                if proposals > cfg.high_horizon:  # l. 12-13
                    failure = PROPOSALS
                    break
                subgoal, action = self.propose(s, target, train, memo)  # l. 15
                if train and not self.is_legal(s, subgoal, target, rng.random() < eps):
                    penalties.append((s, action, target))
                elif subgoal >= 0:
                    stack.append(subgoal)  # l. 16-17
                continue
            # l. 19-29: the low level walks towards the target
            step_frames = [] if record_frames else None
            by_cell = len(stack) > 1 and cfg.subgoal_match == "cell"
            run = run_low(
                world,
                self.low,
                s,
                target,
                cfg.low_horizon,
                cfg.low_horizon_unit,
                world.max_steps - log.steps,
                eps if train else 0.0,
                rng,
                self._cell_of if by_cell else self._goal_of,
                step_frames,
                self._cell(target) if by_cell else target,
            )
            log.add(run, target)
            if train:
                self.reachable.add_run(run.poses)
            end = run.poses[-1]
            solution.append(end)  # l. 30
            if end != s:
                chain.append(end)
                chain_steps.append(log.steps)
            elif not train and cfg.retry_stuck:
                memo["avoid"].add((s, self._cell(target)))
                memo["refused"] = True
                if len(stack) > 1:
                    stack.pop()
            elif not train:
                failure = STUCK
            while stack and self._reached(end, stack[-1], final=len(stack) == 1):  # l. 25-26
                stack.pop()
            if frames is not None:
                frames += [(p, list(stack)) for p in step_frames]
            s = end
            if not stack:  # l. 31-33
                break
            if failure == STUCK:
                break
            if log.steps >= world.max_steps:
                failure = TIMEOUT
                break
        return EpisodeRecord(
            success=not stack,
            failure=SUCCESS if not stack else failure,
            steps=log.steps,
            proposals=proposals,
            low_runs=log.runs,
            low_successes=log.successes,
            solution=solution,
            chains=[HighChain(chain, chain_steps)],
            low_states=log.states,
            low_actions=log.actions,
            low_next=log.nexts,
            low_goals=log.goals,
            penalties=penalties,
            frames=frames,
        )

    def train_episode(self, episode: int) -> EpisodeStats:
        start, goal = self.world.sample_start_goal(self.rngs["episodes"])
        record = self.run_episode(start, goal, self.cfg.epsilon(episode), train=True)
        self.end_of_episode(record)
        # l. 38; the low level's steps run beside the high level's when they have a process of their own
        low_steps = self.low.update_async() if self.cfg.low_learning else no_update
        high_loss = self.high.update()
        low = low_steps()
        return EpisodeStats(
            success=record.success,
            steps=record.steps,
            extra={"loss": low.loss, "high_loss": high_loss, "subgoals": record.proposals},
        )

    def exploration(self, episode: int) -> float:
        return self.cfg.epsilon(episode)

    def test(self, starts: np.ndarray, goals: np.ndarray, rng: np.random.Generator) -> TestResults:
        records = [self.run_episode(int(s), int(g), 0.0, train=False, test_rng=rng) for s, g in zip(starts, goals)]
        return TestResults(
            steps=np.array([r.steps for r in records]),
            success=np.array([r.success for r in records]),
            failure=np.array([r.failure for r in records]),
            subgoals=np.array([min(r.proposals, self.cfg.high_horizon) for r in records]),
            low_runs=sum(r.low_runs for r in records),
            low_successes=sum(r.low_successes for r in records),
        )

    def trace(self, start: int, goal: int, rng: np.random.Generator) -> Trace:
        record = self.run_episode(start, goal, 0.0, train=False, record_frames=True, test_rng=rng)
        poses = [p for p, _ in record.frames]
        stacks = [st for _, st in record.frames]
        return Trace(goal=goal, poses=poses, stacks=stacks, success=record.success, solution=record.solution)

    def diagnostics(self) -> dict[str, float]:
        return {
            "low_replay": float(len(self.low.buffer)),
            "high_replay": float(len(self.high.buffer)),
        }

    def start_update_process(self, threads: int) -> None:
        self.low.run_updates_in_process(threads)

    def close(self) -> None:
        self.low.close()

    def learner_state(self) -> dict:
        return {"low": self.low.state_dict(), "high": self.high.state_dict(), "reachable": self.reachable.state_dict()}

    def load_learner_state(self, state: dict) -> None:
        self.low.load_state_dict(state["low"])
        self.high.load_state_dict(state["high"])
        self.reachable.load_state_dict(state["reachable"])
