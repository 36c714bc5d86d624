"""How the continuous low level's gradient steps per environment step were chosen: each candidate
trained on a PointMaze with a seed no published row uses, for a budget of environment steps, judged
on validation draws (tasks that leave out every task of the run's test), never on a test.

    python benchmarks/continuous_defaults.py [--algo sac-her] [--env PointMaze_UMaze-v3]
        [--steps 60000] [--seeds 10] [--rates 1 0.25] [--episodes 500]

prints, per candidate and seed, the validation success, steps over the lower bound, the
environment steps by the first evaluation at or above 0.9, and the training wall-clock.
"""

from __future__ import annotations

import argparse
import csv
import tempfile
import time
from pathlib import Path

from subgoal.experiments.config import parse_set
from subgoal.experiments.runs.trainer import Trainer
from subgoal.experiments.setup import resolve_config


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algo", default="sac-her")
    parser.add_argument("--env", default="PointMaze_UMaze-v3")
    parser.add_argument("--steps", type=int, default=60_000)
    parser.add_argument("--seeds", type=int, nargs="+", default=[10])
    parser.add_argument("--rates", type=float, nargs="+", default=[1.0, 0.25])
    parser.add_argument("--episodes", type=int, default=500, help="validation episodes")
    args = parser.parse_args()
    key = "agent.sac.updates_per_step" if args.algo == "sac-her" else "agent.low_continuous.updates_per_step"
    print(f"{args.algo} on {args.env}, {args.steps:,} environment steps, {args.episodes} validation episodes")
    print("| updates a step | seed | validation success | steps / bound | env steps to eval ≥ 0.9 | wall s |")
    print("|---|---|---|---|---|---|")
    for rate in args.rates:
        for seed in args.seeds:
            overrides = [f"{key}={rate}", f"protocol.max_env_steps={args.steps}", "protocol.test_episodes=200"]
            cfg = resolve_config(args.algo, env=args.env, seed=seed, episodes=100_000, overrides=parse_set(overrides))
            with tempfile.TemporaryDirectory() as tmp:
                out = Path(tmp) / "run"
                trainer = Trainer.create(cfg, out, quiet=True)
                tic = time.perf_counter()
                trainer.train()
                wall = time.perf_counter() - tic
                result = Trainer.load(out, quiet=True).final_test(
                    episodes=args.episodes, write=False, stream="validation"
                )
                rows = list(csv.DictReader((out / "metrics.csv").open()))
            first = next((int(r["env_steps"]) for r in rows if float(r["success_rate"]) >= 0.9), None)
            print(
                f"| {rate:g} | {seed} | {result['success_rate']:.3f} | {result['steps_over_optimal']:.3f} "
                f"| {first if first is not None else '–'} | {wall:.0f} |"
            )


if __name__ == "__main__":
    main()
