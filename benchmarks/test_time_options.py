"""What the decision options add at test time to agents already trained: the same checkpoints,
the same 1000 test draws, one option switched on after another.

    python benchmarks/test_time_options.py RUN_DIR [RUN_DIR ...] [--episodes 1000]
        [--margins 0.25 0.5 1 2] [--draws-offset 100]

The ladder: the thesis's decisions (no shortcut, stack cells allowed, a stuck greedy run ends the
episode, the best candidate by Q), then + ``agent.shortcut=test``, + ``agent.exclude_stack`` (RCVL
only), + ``agent.retry_stuck``, + ``agent.step_tiebreak=test`` (RCVL only) at each of ``--margins``
(default: the configured margin), + ``agent.memory_search=test`` (RCVL only), + ``agent.retry_loops``,
+ ``agent.low_break_loops``.
``--draws-offset K`` tests on the draws of test seed ``seed + K`` instead of the run's own: held-out
draws on which to choose a margin before reporting on the run's own test. Prints, per run and rung,
test success, steps / optimal, subgoals per episode and the failure shares, then the mean over runs
per rung. Nothing on disk changes.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from subgoal.experiments.config import apply
from subgoal.experiments.runs.trainer import Trainer

LADDER = [
    (
        "thesis",
        {
            "shortcut": "never",
            "exclude_stack": False,
            "retry_stuck": False,
            "step_tiebreak": "never",
            "memory_search": "never",
            "retry_loops": False,
            "low_break_loops": False,
        },
    ),
    ("+shortcut", {"shortcut": "test"}),
    ("+exclude_stack", {"exclude_stack": True}),
    ("+retry_stuck", {"retry_stuck": True}),
]


AFTER_TIEBREAK = [
    ("+memory_search", {"memory_search": "test"}),
    ("+retry_loops", {"retry_loops": True}),
    ("+low_break_loops", {"low_break_loops": True}),
]


def ladder(margins: list[float] | None) -> list[tuple[str, dict]]:
    if not margins:
        return [*LADDER, ("+step_tiebreak", {"step_tiebreak": "test"}), *AFTER_TIEBREAK]
    tiebreaks = [(f"+step_tiebreak {m:g}", {"step_tiebreak": "test", "step_tiebreak_margin": m}) for m in margins]
    return LADDER + tiebreaks + AFTER_TIEBREAK


COLUMNS = ["success_rate", "steps_over_optimal", "subgoals_per_episode", "fail_proposals", "fail_stuck", "fail_timeout"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", type=Path, nargs="+")
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--margins", type=float, nargs="+", help="step_tiebreak margins to try, one rung each")
    parser.add_argument("--draws-offset", type=int, default=0, help="test on the draws of test seed seed + K")
    args = parser.parse_args()
    tic = time.perf_counter()
    rungs = ladder(args.margins)
    table: dict[str, list[list[float]]] = {name: [] for name, _ in rungs}
    print(f"{'run':<60} {'rung':<15} " + " ".join(f"{c:>20}" for c in COLUMNS))
    for run in args.runs:
        trainer = Trainer.load(run, quiet=True)
        agent = trainer.cfg.agent
        for name, options in rungs:
            known = {k: v for k, v in options.items() if hasattr(agent, k)}
            if not known:
                continue
            apply(agent, known)
            result = trainer.final_test(episodes=args.episodes, seed=trainer.cfg.seed + args.draws_offset, write=False)
            row = [float(result.get(c, np.nan)) for c in COLUMNS]
            table[name].append(row)
            print(f"{str(run):<60} {name:<15} " + " ".join(f"{v:>20.3f}" for v in row))
    draws = f"test seed = seed + {args.draws_offset}" if args.draws_offset else "the runs' own test draws"
    print(f"\nmean over runs ({args.episodes} test episodes each, {draws}):")
    for name, rows in table.items():
        if rows:
            mean = np.mean(rows, axis=0)
            print(f"{name:<15} ({len(rows)} runs) " + " ".join(f"{c}={v:.3f}" for c, v in zip(COLUMNS, mean)))
    print(f"{time.perf_counter() - tic:.0f} s")


if __name__ == "__main__":
    main()
