"""How HierQ's replay and hindsight defaults were chosen: candidate settings trained on
FourRooms-15x15 with seeds that no published row uses, judged on validation draws (tasks that leave
out every task of the run's test), never on a test.

    python benchmarks/hierq_defaults.py [--episodes 25000] [--seeds 10 11] [--levels 2]

prints, per candidate and seed, the validation success and steps over optimal, and each candidate's
mean. Each candidate names only the keys it changes from the settings before the choice (replay of
200,000 per level, 4 hindsight goals per transition); the chosen defaults are the best mean.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from subgoal.experiments.config import parse_set
from subgoal.experiments.runs.trainer import Trainer
from subgoal.experiments.setup import resolve_config

BEFORE = ["agent.buffer_size=200000", "agent.relabels=4"]
CANDIDATES = {
    "before the choice": [],
    "alpha 1": ["agent.alpha=1.0"],
    "8 hindsight goals": ["agent.relabels=8"],
    "40 updates an episode": ["agent.updates_per_episode=40"],
    "replay 1e6": ["agent.buffer_size=1000000"],
    "replay 1e6, 8 hindsight goals": ["agent.buffer_size=1000000", "agent.relabels=8"],
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=25_000)
    parser.add_argument("--seeds", type=int, nargs="+", default=[10, 11])
    parser.add_argument("--levels", type=int, default=2)
    args = parser.parse_args()
    print("| candidate | seed | validation success | steps / optimal | wall s |")
    print("|---|---|---|---|---|")
    means = {}
    for name, sets in CANDIDATES.items():
        successes = []
        for seed in args.seeds:
            overrides = [*BEFORE, *sets, f"agent.levels={args.levels}"]
            overrides += ["protocol.checkpoint_every=25000", "protocol.eval_every=500"]
            cfg = resolve_config(
                "hierq", env="FourRooms-15x15", seed=seed, episodes=args.episodes, overrides=parse_set(overrides)
            )
            with tempfile.TemporaryDirectory() as tmp:
                tic = time.perf_counter()
                trainer = Trainer.create(cfg, Path(tmp) / "run", quiet=True)
                trainer.train()
                result = trainer.final_test(write=False, stream="validation")
                wall = time.perf_counter() - tic
            successes.append(result["success_rate"])
            print(
                f"| {name} | {seed} | {result['success_rate']:.3f} | {result['steps_over_optimal']:.3f} | {wall:.0f} |"
            )
        means[name] = float(np.mean(successes))
    print()
    for name, mean in means.items():
        print(f"{name}: mean validation success {mean:.3f}")


if __name__ == "__main__":
    main()
