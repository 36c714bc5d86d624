"""What the decision options add at test time to agents already trained: the same checkpoints,
the same 1000 test draws, one option switched on after another.

    python benchmarks/test_time_options.py RUN_DIR [RUN_DIR ...] [--episodes 1000]

The ladder: the thesis's decisions (no shortcut, stack cells allowed, a stuck greedy run ends the
episode), then + ``agent.shortcut=test``, + ``agent.exclude_stack`` (RCVL only), + ``agent.retry_stuck``.
Prints, per run and rung, test success, steps / optimal, subgoals per episode and the failure
shares, then the mean over runs per rung. Nothing on disk changes.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from subgoal.experiments.config import apply
from subgoal.experiments.trainer import Trainer

LADDER = [
    ("thesis", {"shortcut": "never", "exclude_stack": False, "retry_stuck": False}),
    ("+shortcut", {"shortcut": "test"}),
    ("+exclude_stack", {"exclude_stack": True}),
    ("+retry_stuck", {"retry_stuck": True}),
]
COLUMNS = ["success_rate", "steps_over_optimal", "subgoals_per_episode", "fail_proposals", "fail_stuck", "fail_timeout"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", type=Path, nargs="+")
    parser.add_argument("--episodes", type=int, default=1000)
    args = parser.parse_args()
    tic = time.perf_counter()
    table: dict[str, list[list[float]]] = {name: [] for name, _ in LADDER}
    print(f"{'run':<60} {'rung':<15} " + " ".join(f"{c:>20}" for c in COLUMNS))
    for run in args.runs:
        trainer = Trainer.load(run, quiet=True)
        agent = trainer.cfg.agent
        for name, options in LADDER:
            known = {k: v for k, v in options.items() if hasattr(agent, k)}
            if not known:
                continue
            apply(agent, known)
            result = trainer.final_test(episodes=args.episodes, write=False)
            row = [float(result.get(c, np.nan)) for c in COLUMNS]
            table[name].append(row)
            print(f"{str(run):<60} {name:<15} " + " ".join(f"{v:>20.3f}" for v in row))
    print(f"\nmean over runs ({args.episodes} test episodes each, the runs' own test draws):")
    for name, rows in table.items():
        if rows:
            mean = np.mean(rows, axis=0)
            print(f"{name:<15} ({len(rows)} runs) " + " ".join(f"{c}={v:.3f}" for c, v in zip(COLUMNS, mean)))
    print(f"{time.perf_counter() - tic:.0f} s")


if __name__ == "__main__":
    main()
