"""The goal-stack episode of LRGP and RCVL (thesis Algorithm 4, l. 4-35).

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
                unreachable from s and drops it if it is a subgoal;
             retry_loops, test: so does a run after which state and stack
                are as they were once before]                               (ours)
            solution.append(s); is_reachable gets the run's pairs           (30)
            pop every stack entry the run's end achieves                    (25-26)
            stack empty: success; world time-out: fail                      (31-33)

What follows the episode (l. 36-38) is ``HierarchicalAgent.train_episode``'s.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from subgoal.algorithms.base import PROPOSALS, STUCK, SUCCESS, TIMEOUT
from subgoal.algorithms.hierarchical import EpisodeRunner
from subgoal.algorithms.options import acts_now
from subgoal.hierarchy.episode import EpisodeContext, EpisodeRecord, HighChain
from subgoal.hierarchy.lockstep import Episode, answered
from subgoal.hierarchy.low_run import LowLog


@dataclass
class _Episode:
    """The state of one goal-stack episode as it runs."""

    state: int
    ctx: EpisodeContext
    frames: list[tuple[int, list[int]]] | None
    solution: list[int] = field(default_factory=list)
    chain: list[int] = field(default_factory=list)  # the high-level states: start and every run's new end
    chain_steps: list[int] = field(default_factory=list)
    log: LowLog = field(default_factory=LowLog)
    penalties: list[tuple[int, int, int]] = field(default_factory=list)
    # retry_loops: each greedy run's (start, target, achieved), and after how many runs each (state, stack) was
    greedy_runs: list[tuple[int, int, bool]] = field(default_factory=list)
    seen: dict[tuple[int, tuple[int, ...]], int] = field(default_factory=dict)
    proposals: int = 0
    failure: str = SUCCESS

    def record(self) -> EpisodeRecord:
        done = not self.ctx.stack
        return EpisodeRecord(
            success=done,
            failure=SUCCESS if done else self.failure,
            steps=self.log.steps,
            proposals=self.proposals,
            low_runs=self.log.runs,
            low_successes=self.log.successes,
            solution=self.solution,
            chains=[HighChain(self.chain, self.chain_steps)],
            low_states=self.log.states,
            low_actions=self.log.actions,
            low_next=self.log.nexts,
            low_goals=self.log.goals,
            low_trajectories=self.log.trajectories or None,
            penalties=self.penalties,
            frames=self.frames,
        )


class GoalStackRunner(EpisodeRunner):
    """Algorithm 4's episodes: proposals pushed onto a goal stack, low runs popping it. Of ``cfg`` it
    reads H_h (and its test budget), the subgoal match and the goal-stack options (shortcut, retry_stuck,
    retry_loops)."""

    def episode(
        self, start: int, goal: int, eps: float, train: bool, record_frames=False, test_rng=None
    ) -> Episode[EpisodeRecord]:
        ctx = EpisodeContext(train=train, stack=[goal], test_rng=test_rng)  # l. 7
        ep = _Episode(start, ctx, [(start, [])] if record_frames else None, [start], [start], [0])  # l. 6
        ep.seen[(start, (goal,))] = 0
        shortcut = acts_now(self.cfg.shortcut, train)
        budget = self.cfg.proposal_budget(train)
        while True:
            if shortcut:
                self.take_shortcut(ep.state, ctx)
            target = ctx.stack[-1]  # l. 9
            explore = train and self.rng.random() < eps
            if not (self.one_run_away(ep.state, target, ctx) or explore):  # l. 10-11
                ep.proposals += 1
                if ep.proposals > budget:  # l. 12-13
                    ep.failure = PROPOSALS
                    break
                yield from self._propose(ep, target, eps)
                continue
            if not (yield from self._walk(ep, target, eps)):
                break
        return ep.record()

    def _propose(self, ep: _Episode, target: int, eps: float) -> Episode[None]:
        """l. 15-17: a subgoal onto the stack, or in training a penalty for an illegal one."""
        subgoal, action = yield from answered(self.proposer.propose(ep.state, target, ep.ctx))  # l. 15
        if ep.ctx.train and not self.proposer.is_legal(ep.state, subgoal, target, self.rng.random() < eps):
            ep.penalties.append((ep.state, action, target))
        elif subgoal >= 0:
            ep.ctx.stack.append(subgoal)  # l. 16-17

    def _walk(self, ep: _Episode, target: int, eps: float) -> Episode[bool]:
        """l. 19-33: a low run towards the target and what it achieves; False when the episode ends."""
        ctx, stack, s = ep.ctx, ep.ctx.stack, ep.state
        step_frames = [] if ep.frames is not None else None
        by_cell = len(stack) > 1 and self.cfg.subgoal_match == "cell"
        run = yield from answered(
            self.low.walk(
                s,
                target,
                self.world.max_steps - ep.log.steps,
                eps if ctx.train else 0.0,
                self.rng if ctx.train else None,
                self._cell(target) if by_cell else None,
                step_frames,
                break_loops=self.cfg.low_break_loops and not ctx.train,
            )
        )
        ep.log.add(run, target)
        if ctx.train:
            self.reachable.add_run(run.poses)
        end = run.poses[-1]
        ep.solution.append(end)  # l. 30
        if end != s:
            ep.chain.append(end)
            ep.chain_steps.append(ep.log.steps)
        elif not ctx.train and self.cfg.retry_stuck:
            ctx.mark_unreachable(s, self._cell(target))
            if len(stack) > 1:
                stack.pop()
        elif not ctx.train:
            ep.failure = STUCK
        while stack and self._reached(end, stack[-1], final=len(stack) == 1):  # l. 25-26
            stack.pop()
        if self.cfg.retry_loops and not ctx.train:
            self._break_loop(ep, (s, target, run.achieved), end)
        if ep.frames is not None:
            ep.frames += [(p, list(stack)) for p in step_frames]
        ep.state = end
        if not stack or ep.failure == STUCK:  # l. 31-33
            return False
        if ep.log.steps >= self.world.max_steps:
            ep.failure = TIMEOUT
            return False
        return True

    def _break_loop(self, ep: _Episode, run: tuple[int, int, bool], end: int) -> None:
        """A greedy episode back in a state and stack it has been in would go round the same loop until
        its budget is spent: the loop's latest run that fell short of its target (or else its last
        run) is marked unreachable from where it began."""
        ep.greedy_runs.append(run)
        now = (end, tuple(ep.ctx.stack))
        if now in ep.seen:
            loop = ep.greedy_runs[ep.seen[now] :]
            start, target, _ = next((r for r in reversed(loop) if not r[2]), loop[-1])
            ep.ctx.mark_unreachable(start, self._cell(target))
        ep.seen[now] = len(ep.greedy_runs)

    def _reached(self, pose: int, entry: int, final: bool) -> bool:
        """Whether ``pose`` reaches a stack entry: the goal exactly, a subgoal as ``subgoal_match`` says."""
        return self.low.reached(pose, entry, final, by_cell=self.cfg.subgoal_match == "cell")

    def _cell(self, goal: int) -> int:
        return int(self.world.goal_cell(goal))

    def one_run_away(self, state: int, target: int, ctx: EpisodeContext) -> bool:
        """Algorithm 4 l. 10's is_reachable, less the targets a greedy run from ``state`` failed to move towards."""
        avoid = ctx.avoid  # empty in training: no cell lookup on the hot path
        return self.reachable.contains(state, target) and not (avoid and (state, self._cell(target)) in avoid)

    def take_shortcut(self, state: int, ctx: EpisodeContext) -> None:
        """Target the deepest stack entry one run away and drop the subgoals above it (ours)."""
        stack = ctx.stack
        for depth in range(len(stack) - 1):
            if self.one_run_away(state, stack[depth], ctx):
                del stack[depth + 1 :]
                return
