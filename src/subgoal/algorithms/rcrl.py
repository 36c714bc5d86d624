"""RCRL, Reverse Curriculum Recursive Learning (thesis §4.4, Algorithm 3), and the
levelled repair the thesis proposes (§6.1.2).

The high-level SAC actor proposes *starting states* between the current start
(css) and the current goal (cgs); the agent is positioned on a proposed start
by hand (the world's manual positioning), solves the last sub-trajectory first,
and the recursion folds back towards the episode's start:

    starting_states <- [g, s]; css, cgs <- list[1], list[0]                   (4-5)
    loop:
        if not (is_reachable(css, cgs) or explore):                          (7-8)
            more than H_h proposals: fail                                    (9-11)
            new <- propose(css, cgs), resampled (bounded) off walls and
                   earlier proposals; illegal -> penalty                     (12)
            insert new at index 1; roll out the accumulated experience     (13)
            css, cgs <- list[1], list[0]; the agent is moved to css          (14)
        else:
            low run from css towards cgs                                     (16-29)
            reached: pop cgs; css, cgs <- list[1], list[0] (move back)       (23-26)
            not reached: the run's end becomes the current start
            store the high-level step (css before, css after)                (30-31)
            one element left: success                                        (32-34)
    roll out the experience left at the end of the episode                   (37)

Rolling out at every proposal breaks the high-level chain into pieces (the
thesis's diagnosis of RCRL's failure, §6.1.1). With ``levelled=True`` each
recursion depth keeps its own chain, continued when the recursion folds back
to it, and every level is relabelled once, at the end of the episode.
"""

from __future__ import annotations

from dataclasses import dataclass

from subgoal.algorithms.base import PROPOSALS, STUCK, SUCCESS, TIMEOUT
from subgoal.algorithms.hierarchical import EpisodeRunner, HierarchicalAgent, HierarchyConfig
from subgoal.algorithms.proposers import ActorProposer
from subgoal.hierarchy.episode import EpisodeContext, EpisodeRecord, HighChain
from subgoal.hierarchy.lockstep import Episode, answered
from subgoal.hierarchy.low_run import LowLog
from subgoal.worlds.core import World


@dataclass
class RCRLConfig(HierarchyConfig):
    """RCRL. Defaults: thesis Table A.1 unless noted.

    Attributes:
        levelled: The §6.1.2 repair: one continuous high-level chain per recursion depth.
        max_resample: Proposals drawn again at most this often when they land on a wall or on an
            earlier proposal (the original looped without bound).
        require_allowed: Only visited states are legal proposals, with the epsilon override (the
            original's filter; §6.1.1 suggests it).
    """

    levelled: bool = False
    max_resample: int = 10
    require_allowed: bool = True

    def validate(self) -> None:
        super().validate()
        if self.max_resample < 0:
            raise ValueError(f"max_resample must be >= 0, got {self.max_resample}")
        if self.goal_mode != "pose":
            raise ValueError("RCRL proposes 3-D starting states: goal_mode must be 'pose'")
        if self.shortcut != "never" or self.retry_stuck or self.retry_loops:
            raise ValueError(
                "RCRL keeps a list of starting states, not a stack: shortcut, retry_stuck and retry_loops do not apply"
            )


class StartListRunner(EpisodeRunner):
    """Algorithm 3's episodes: proposed starting states, the agent moved onto them by hand (the
    world's manual positioning), the recursion folding back towards the episode's start. Of ``cfg``
    it reads H_h (and its test budget), ``levelled`` and ``max_resample``."""

    def _draw_start(self, css: int, cgs: int, ctx: EpisodeContext, proposed: set) -> Episode[tuple[int, int]]:
        """A proposal off walls and off earlier proposals, drawn again at most ``max_resample`` times
        (sampled in training; at test the deterministic proposal with integer noise)."""
        subgoal, action = yield from answered(self.proposer.propose(css, cgs, ctx))
        for _ in range(self.cfg.max_resample):
            if subgoal >= 0 and subgoal not in proposed:
                break
            ctx.refused = True
            subgoal, action = yield from answered(self.proposer.propose(css, cgs, ctx))
        return subgoal, action

    def episode(self, start, goal, eps, train, record_frames=False, test_rng=None) -> Episode[EpisodeRecord]:
        cfg, world, rng = self.cfg, self.world, self.rng
        rec = _Recursion(start, goal, cfg.levelled, record_frames)  # l. 4-5: css = start, cgs = goal
        proposals, budget = 0, cfg.proposal_budget(train)
        log, penalties = LowLog(), []
        ctx = EpisodeContext(train=train, test_rng=test_rng)
        failure = SUCCESS
        while True:
            css, cgs = rec.css, rec.cgs
            explore = train and rng.random() < eps
            if not (self.reachable.contains(css, cgs) or explore):  # l. 7-8
                proposals += 1
                if proposals > budget:  # l. 9-11
                    failure = PROPOSALS
                    break
                new, action = yield from self._draw_start(css, cgs, ctx, rec.proposed)  # l. 12
                if train and not (
                    self.proposer.is_legal(css, new, cgs, rng.random() < eps) and new not in rec.proposed
                ):
                    penalties.append((css, action, cgs))
                    continue
                if new >= 0:
                    rec.propose(new, log.steps)  # l. 13-14: roll out, the agent moved onto the new start
                continue
            run = yield from self.low.walk(
                css,
                cgs,
                world.max_steps - log.steps,
                eps if train else 0.0,
                rng if train else None,
                break_loops=self.cfg.low_break_loops and not train,
            )
            # l. 16-29
            before = log.steps
            log.add(run, cgs)
            if train:
                self.reachable.add_run(run.poses)
            rec.walked(run.poses)
            end = run.poses[-1]
            if end != css:
                rec.levels[-1].append((css, end, before, log.steps))  # l. 30-31
            elif not train:
                failure = STUCK
                break
            if run.achieved:
                if rec.solved(log.steps):  # l. 24-25, 32-34: fold back to the older start, or done
                    break
            else:
                rec.starts[1] = end  # the next try starts where this run ended
            if log.steps >= world.max_steps:
                failure = TIMEOUT
                break
        chains = rec.finish()  # l. 37: what is left is relabelled now (the original skipped this)
        success = len(rec.starts) == 1
        return EpisodeRecord(
            success=success,
            failure=SUCCESS if success else failure,
            steps=log.steps,
            proposals=proposals,
            low_runs=log.runs,
            low_successes=log.successes,
            solution=rec.solution,
            chains=chains,
            low_states=log.states,
            low_actions=log.actions,
            low_next=log.nexts,
            low_goals=log.goals,
            penalties=penalties,
            frames=rec.frames,
            low_pieces=rec.pieces,
        )


class _Recursion:
    """The state of one Algorithm 3 episode: the list of starting states (index 0 the current goal,
    index 1 the current start, ``css``), the high-level runs not yet relabelled (one list per
    recursion depth when levelled, else a single accumulation restarted at every proposal: each run
    is (start, end, steps before, steps after)), the chains relabelled so far, and where the agent
    was moved by hand."""

    def __init__(self, start: int, goal: int, levelled: bool, record_frames: bool):
        self.starts = [goal, start]
        self.levelled = levelled
        self.proposed = {start, goal}
        self.levels: list[list[tuple[int, int, int, int]]] = [[]]
        self.chains: list[HighChain] = []
        self.pieces = [0]  # the agent is moved by hand at every proposal and fold-back
        self.solution = [start]
        self.frames = [(start, [])] if record_frames else None

    @property
    def css(self) -> int:
        return self.starts[1]

    @property
    def cgs(self) -> int:
        return self.starts[0]

    def _close(self, runs) -> None:
        if runs:
            starts = [runs[0][0]] + [r[1] for r in runs]
            steps = [runs[0][2]] + [r[3] for r in runs]
            self.chains.append(HighChain(starts, steps, [r[0] for r in runs]))

    def _moved_to(self, state: int, steps: int) -> None:
        if self.pieces[-1] != steps:
            self.pieces.append(steps)
        if self.frames is not None:
            self.frames.append((state, list(self.starts[:-1])))

    def propose(self, new: int, steps: int) -> None:
        """A proposed starting state: a deeper sub-trajectory (its own chain when levelled; else the
        accumulation is rolled out and restarts), the agent moved onto it."""
        self.proposed.add(new)
        if not self.levelled:
            self._close(self.levels.pop())
        self.levels.append([])
        self.starts.insert(1, new)
        self._moved_to(new, steps)

    def walked(self, poses: list[int]) -> None:
        self.solution.append(poses[-1])
        if self.frames is not None:
            self.frames += [(p, list(self.starts[:-1])) for p in poses[1:]]

    def solved(self, steps: int) -> bool:
        """The current sub-trajectory reached its goal: fold back to the older start; True when the
        episode's own goal was reached."""
        self.starts.pop(0)
        if self.levelled and len(self.levels) > 1:
            self._close(self.levels.pop())
        if len(self.starts) == 1:
            return True
        self._moved_to(self.css, steps)
        return False

    def finish(self) -> list[HighChain]:
        for runs in self.levels:
            self._close(runs)
        return self.chains


class RCRL(HierarchicalAgent):
    """RCRL: the list of starting states of Algorithm 3 with the actor's proposals over the allowed goals."""

    name = "rcrl"
    kinds = ("grid",)  # its manual positioning puts the agent on a chosen pose

    def __init__(self, world: World, cfg: RCRLConfig, seed: int):
        super().__init__(world, cfg, seed)
        self.compose(ActorProposer(world, self.learners.high, cfg.require_allowed), StartListRunner)
