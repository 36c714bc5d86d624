"""A hierarchy's greedy test as the library runs it, against a torch actor, a low-level forward pass
a step and a memory search a proposal.

    python benchmarks/greedy_test_speed.py [--run RUN_DIR] [--episodes 1000] [--repeats 3]

Tests a trained run (``--run``: an RCVL run on Spiral-21x21, whose greedy episodes search the
vicinity memory at every proposal, or an LRGP run, which proposes hundreds of times an episode) on
``--episodes`` of its test draws, alternately as the library runs it and with its savings switched
off: the high level's actor run as a torch module for each proposal, ``GoalDDQN.act`` computing its
Q row at every step, and the vicinity memory keeping at most 64 breadth-first searches. Without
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
from subgoal.learners.sac import GoalSAC


@contextmanager
def without_savings(run):
    """A torch actor, a forward pass for every ``act`` and at most 64 searches kept: what the test
    cost before."""
    remembered_act, kept, numpy_propose = GoalDDQN.act, vicinity.SEARCH_CACHE_BYTES, GoalSAC.propose

    @torch.no_grad()
    def propose(self, state, goal, deterministic, noise=None):
        a, _ = self.actor(self.encoder.inputs([state], [goal]), deterministic=deterministic)
        coords = np.floor(((a[0] + 1) / 2 * self.box).numpy())
        if noise is not None:
            coords = coords + noise
        coords = np.clip(coords, 0, self._dims - 1).astype(np.int64)
        grid = int(np.ravel_multi_index(tuple(coords[::-1]), self._dims[::-1]))
        cell = int(self.world.cell_id[coords[1], coords[0]])
        if cell < 0:
            return -1, grid
        return (cell * 4 + int(coords[2]) if self.world.goal_mode == "pose" else cell), grid

    def act(self, pose, goal, exclude=frozenset()):
        q = self._numpy_q(pose, goal)
        if exclude and len(exclude) < q.shape[-1]:
            q = q.copy()
            q[list(exclude)] = -np.inf
        return int(np.argmax(q))

    GoalDDQN.act, GoalSAC.propose = act, propose
    vicinity.SEARCH_CACHE_BYTES = 64 * 4 * run._trainer.world.n_cells
    try:
        yield
    finally:
        GoalDDQN.act, vicinity.SEARCH_CACHE_BYTES, GoalSAC.propose = remembered_act, kept, numpy_propose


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
        ("recomputed", "torch actor, a Q row a step, 64 searches kept"),
        ("kept", "numpy actor, Q rows remembered, every search kept"),
    ):
        seconds = statistics.median(times[name])
        print(f"| {label} | {seconds:.2f} | {1000 * seconds / args.episodes:.2f} |")
    print(f"ratio {recomputed / kept:.2f}x; results identical: {results['kept'] == results['recomputed']}")


if __name__ == "__main__":
    main()
