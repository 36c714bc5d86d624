"""Whether the proposal budget H_h is what a trained hierarchy's failures spend: the same
checkpoints and test draws, tested with other budgets (``agent.test_budget_factor``: at test H_h is
only the budget; no penalty is learned from it).

    python benchmarks/proposal_budget.py RUN_DIR [RUN_DIR ...] [--factors 1 2 4] [--episodes 1000]
        [--stream validation]

Prints per run and budget: test success, steps / optimal, subgoals per episode, the failure
shares, and the share of test episodes that spent the whole budget on proposals without one low
run (a backward chain of subgoals from the goal that never met a state one run away). The test's
draws by default; ``--stream validation`` draws none of its tasks (where a budget is chosen).
Nothing on disk changes.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from subgoal.experiments.runs.trainer import Trainer

COLUMNS = ["success_rate", "steps_over_optimal", "subgoals_per_episode", "fail_proposals", "fail_stuck", "fail_timeout"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", type=Path, nargs="+")
    parser.add_argument("--factors", type=int, nargs="+", default=[1, 2, 4], help="test budgets as multiples of H_h")
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--stream", choices=["test", "validation"], default="test")
    args = parser.parse_args()
    tic = time.perf_counter()
    print(f"{'run':<50} {'budget':>6} " + " ".join(f"{c:>20}" for c in COLUMNS) + f" {'no_low_run':>12}")
    for run in args.runs:
        trainer = Trainer.load(run, quiet=True)
        agent, runner = trainer.cfg.agent, trainer.algo.runner
        episode = runner.episode
        stalled = []

        def counted(*a, episode=episode, stalled=stalled, **k):
            record = yield from episode(*a, **k)
            stalled.append(not record.success and record.low_runs == 0)
            return record

        runner.episode = counted
        for factor in args.factors:
            agent.test_budget_factor = factor
            budget = agent.proposal_budget(train=False)
            stalled.clear()
            result = trainer.final_test(episodes=args.episodes, write=False, stream=args.stream)
            row = [float(result.get(c, np.nan)) for c in COLUMNS]
            print(f"{str(run):<50} {budget:>6} " + " ".join(f"{v:>20.3f}" for v in row) + f" {np.mean(stalled):>12.3f}")
    seconds = time.perf_counter() - tic
    print(f"{seconds:.0f} s, trained after episode {trainer.episode}, {args.episodes} {args.stream} episodes")


if __name__ == "__main__":
    main()
