"""Where a trained hierarchy's extra steps come from: the high level's waypoints or the low level's runs.

    python benchmarks/path_excess.py RUN_DIR [RUN_DIR ...] [--episodes 1000] [--draws-offset K]

For each run's newest checkpoint, the greedy test on the run's own test draws (or those of test
seed ``seed + K``), episode by episode. For every successful episode: the optimum (the shortest
path from start to goal), the plan (the shortest path through the same waypoints: start, then the
end of every low run, Σ d(w_i, w_i+1)) and the steps taken. steps / optimal = (plan / optimal) ×
(steps / plan): the first factor is the high level's choice of waypoints, the second the low
level's detours between them. Prints the means of the three ratios (the first is the test's
steps / optimal), the share of episodes each factor makes longer, the steps they add, and the low
runs taken against the fewest that could cover the optimum (ceil(optimal / H_l)): a high level that
counts its cost in runs (``agent.high_reward: runs``) is indifferent to the steps within those.
The shortest paths are the oracle's BFS, which no decision uses. Nothing on disk changes.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from subgoal.experiments.evaluation import TEST_STREAM
from subgoal.experiments.trainer import Trainer


def excess(run: Path, episodes: int, draws_offset: int) -> dict[str, float]:
    trainer = Trainer.load(run, quiet=True)
    world, oracle, algo = trainer.world, trainer.oracle, trainer.algo
    rng = np.random.default_rng([trainer.cfg.seed + draws_offset, TEST_STREAM])
    starts, goals = world.sample_start_goal(rng, episodes)
    optimal = oracle.steps(starts, goals)
    horizon = trainer.cfg.agent.low_horizon
    taken, planned, best, runs, wins = [], [], [], [], 0
    for s, g, opt in zip(starts.tolist(), goals.tolist(), optimal.tolist()):
        record = algo.runner.run(s, g, 0.0, train=False, test_rng=rng)  # as Algorithm.test, draw for draw
        if not record.success:
            continue
        wins += 1
        waypoints = np.asarray(record.solution, dtype=np.int64)
        legs = oracle.pose_distances(waypoints[:-1])[np.arange(len(waypoints) - 1), waypoints[1:]]
        taken.append(record.steps)
        planned.append(int(legs.sum()))
        best.append(opt)
        runs.append(len(waypoints) - 1)
    taken, planned, best, runs = (np.asarray(x, float) for x in (taken, planned, best, runs))
    return {
        "success": wins / episodes,
        "steps/optimal": float(np.mean(taken / best)),
        "plan/optimal": float(np.mean(planned / best)),
        "steps/plan": float(np.mean(taken / planned)),
        "longer plan": float(np.mean(planned > best)),
        "low detour": float(np.mean(taken > planned)),
        "plan adds": float(np.mean(planned - best)),
        "low adds": float(np.mean(taken - planned)),
        "low runs": float(np.mean(runs)),
        "fewest runs": float(np.mean(np.ceil(best / horizon))),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", type=Path, nargs="+")
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--draws-offset", type=int, default=0, help="test on the draws of test seed seed + K")
    args = parser.parse_args()
    tic = time.perf_counter()
    rows = []
    for run in args.runs:
        row = excess(run, args.episodes, args.draws_offset)
        rows.append(row)
        print(f"{run}: " + ", ".join(f"{k} {v:.3f}" for k, v in row.items()), flush=True)
    if len(rows) > 1:
        print(f"mean of {len(rows)} runs: " + ", ".join(f"{k} {np.mean([r[k] for r in rows]):.3f}" for k in rows[0]))
    draws = f"test seed = seed + {args.draws_offset}" if args.draws_offset else "the runs' own test draws"
    print(f"{args.episodes} episodes a run, {draws}; {time.perf_counter() - tic:.0f} s")


if __name__ == "__main__":
    main()
