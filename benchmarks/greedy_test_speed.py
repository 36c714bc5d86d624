"""A hierarchy's greedy test as the library runs it, against its episodes one at a time and against
a torch actor, a low-level forward pass a step and a memory search a proposal.

    python benchmarks/greedy_test_speed.py [--run RUN_DIR] [--episodes 1000] [--repeats 3]

Tests a trained run (``--run``: an RCVL run on Spiral-21x21, whose greedy episodes search the
vicinity memory at every proposal, or an LRGP run, which proposes hundreds of times an episode) on
``--episodes`` of its test draws, in turn: as the library runs it (the episodes in lock step, their
reads in shared calls: ``hierarchy/lockstep.py``); one episode after another; and one after
another with the other savings switched off as well: the high level's actor run as a torch module
for each proposal, the low level computing its Q row at every step, and the vicinity memory
keeping at most 64 breadth-first searches. Without ``--run`` it first trains RCVL on
FourRooms-15x15 for ``--train`` episodes (seed 0, defaults). Prints the median seconds of each way
over ``--repeats``, the ratios, and whether the tests' results agree to the last digit (the
savings are exact; the lock step's batched products round unlike single rows', so a decision
within float32 rounding of a tie could part). One torch thread, one BLAS thread.
Machine-dependent: compare the ratios.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from contextlib import contextmanager, nullcontext

import numpy as np
import torch
from threadpoolctl import threadpool_limits

import subgoal
from subgoal.algorithms import hierarchical
from subgoal.experiments.machine import machine
from subgoal.hierarchy import vicinity
from subgoal.hierarchy.lockstep import alone
from subgoal.learners.ddqn import GoalDDQN
from subgoal.learners.sac import GoalSAC


@contextmanager
def without_savings(run):
    """A torch actor, a Q row computed at every low-level step (none kept) and at most 64 searches
    kept: what the test cost before."""
    known_q, kept, numpy_actor = GoalDDQN.known_q, vicinity.SEARCH_CACHE_BYTES, GoalSAC.actor_out

    @torch.no_grad()
    def actor_out(self, states, goals):
        h = torch.relu(self.actor.trunk(self.encoder.inputs(np.atleast_1d(states), np.atleast_1d(goals))))
        out = torch.cat([self.actor.mu(h), self.actor.log_std(h)], dim=1).numpy()
        return out[0] if np.ndim(states) == 0 else out

    GoalDDQN.known_q, GoalSAC.actor_out = lambda self, pose, goal: None, actor_out
    vicinity.SEARCH_CACHE_BYTES = 64 * 4 * run._trainer.world.n_cells
    try:
        yield
    finally:
        GoalDDQN.known_q, vicinity.SEARCH_CACHE_BYTES, GoalSAC.actor_out = known_q, kept, numpy_actor


@contextmanager
def one_at_a_time():
    """The test's episodes run one after the other, each read its own call."""
    together = hierarchical.in_lock_step
    hierarchical.in_lock_step = lambda episodes: [alone(e) for e in episodes]
    try:
        yield
    finally:
        hierarchical.in_lock_step = together


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", help="a trained hierarchy's run directory")
    parser.add_argument("--train", type=int, default=1000, help="without --run: RCVL's training episodes")
    parser.add_argument("--episodes", type=int, default=1000, help="test episodes")
    parser.add_argument("--repeats", type=int, default=3, help="timed tests each way")
    args = parser.parse_args()
    torch.set_num_threads(1)
    with threadpool_limits(1, user_api="blas"), tempfile.TemporaryDirectory() as tmp:
        run = subgoal.load(args.run) if args.run else subgoal.train("rcvl", episodes=args.train, out=tmp)

        def timed():
            start = time.perf_counter()
            result = run.evaluate(episodes=args.episodes)
            return time.perf_counter() - start, repr({k: v for k, v in result.items() if "wall" not in k})  # nan == nan

        @contextmanager
        def before():
            with one_at_a_time(), without_savings(run):
                yield

        ways = {"before": before, "one at a time": one_at_a_time, "library": nullcontext}
        times: dict[str, list[float]] = {name: [] for name in ways}
        results = {}
        for _ in range(args.repeats):
            for name, way in ways.items():
                with way():
                    seconds, results[name] = timed()
                times[name].append(seconds)
    median = {name: statistics.median(t) for name, t in times.items()}
    print(machine())
    print(f"{run.config.algo} on {run.config.env}, {args.episodes} test episodes, medians of {args.repeats}")
    print("| test | seconds | ms per episode |")
    print("|---|---|---|")
    for name, label in (
        ("before", "one episode at a time; torch actor, a Q row a step, 64 searches kept"),
        ("one at a time", "one episode at a time; numpy actor, Q rows remembered, every search kept"),
        ("library", "in lock step; numpy actor, Q rows remembered, every search kept"),
    ):
        print(f"| {label} | {median[name]:.2f} | {1000 * median[name] / args.episodes:.2f} |")
    print(
        f"savings {median['before'] / median['one at a time']:.2f}x, results identical: "
        f"{results['before'] == results['one at a time']}; "
        f"lock step {median['one at a time'] / median['library']:.2f}x, "
        f"results identical: {results['one at a time'] == results['library']}"
    )


if __name__ == "__main__":
    main()
