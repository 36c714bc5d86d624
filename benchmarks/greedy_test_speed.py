"""A hierarchy's greedy test: with the low level's remembered Q rows and the memory's kept searches,
against a forward pass per step and a search per proposal.

    python benchmarks/greedy_test_speed.py [--run RUN_DIR] [--episodes 1000] [--repeats 3]

Tests a trained run (``--run``, e.g. an RCVL run on Spiral-21x21, whose greedy episodes search the
vicinity memory at every proposal) on ``--episodes`` of its test draws, alternately as the library
runs it and with both of those savings switched off: ``GoalDDQN.act`` computing its Q row at
every step, and the vicinity memory keeping at most 64 breadth-first searches. Without
``--run`` it first trains RCVL on FourRooms-15x15 for ``--train`` episodes (seed 0, defaults).
Prints the median seconds of each way over ``--repeats``, their ratio, and whether the two tests'
results agree to the last digit (they must: the savings are exact). One torch thread, one BLAS
thread. Machine-dependent: compare the ratio.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from contextlib import contextmanager

import numpy as np
import torch
from threadpoolctl import threadpool_limits

import subgoal
from subgoal.experiments.machine import machine
from subgoal.hierarchy import vicinity
from subgoal.learners.ddqn import GoalDDQN


@contextmanager
def without_savings(run):
    """A forward pass for every ``act`` and at most 64 searches kept: what the test cost before."""
    remembered_act, kept = GoalDDQN.act, vicinity.SEARCH_CACHE_BYTES

    def act(self, pose, goal, exclude=frozenset()):
        q = self._numpy_q(pose, goal)
        if exclude and len(exclude) < q.shape[-1]:
            q = q.copy()
            q[list(exclude)] = -np.inf
        return int(np.argmax(q))

    GoalDDQN.act = act
    vicinity.SEARCH_CACHE_BYTES = 64 * 4 * run._trainer.world.n_cells
    try:
        yield
    finally:
        GoalDDQN.act, vicinity.SEARCH_CACHE_BYTES = remembered_act, kept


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
            return time.perf_counter() - start, {k: v for k, v in result.items() if "wall" not in k}

        times: dict[str, list[float]] = {"kept": [], "recomputed": []}
        results = {}
        for _ in range(args.repeats):
            seconds, results["kept"] = timed()
            times["kept"].append(seconds)
            with without_savings(run):
                seconds, results["recomputed"] = timed()
            times["recomputed"].append(seconds)
    kept, recomputed = (statistics.median(times[k]) for k in ("kept", "recomputed"))
    print(machine())
    print(f"{run.config.algo} on {run.config.env}, {args.episodes} test episodes, medians of {args.repeats}")
    print("| test | seconds | ms per episode |")
    print("|---|---|---|")
    for name, label in (
        ("recomputed", "a Q row a step, 64 searches kept"),
        ("kept", "Q rows remembered, every search kept"),
    ):
        seconds = statistics.median(times[name])
        print(f"| {label} | {seconds:.2f} | {1000 * seconds / args.episodes:.2f} |")
    print(f"ratio {recomputed / kept:.2f}x; results identical: {results['kept'] == results['recomputed']}")


if __name__ == "__main__":
    main()
