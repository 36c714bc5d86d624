"""Network width and input encoding of the goal-conditioned DDQN, measured.

Trains DDQN+HER with Table A.3's (128,)x4 and the original code's (256, 256)
networks, each with the original's raw integer inputs and with scaled
coordinates + one-hot direction, and prints test success, steps / optimal and
seconds per 1000 episodes.

    python benchmarks/ddqn_variants.py --env Empty-15x15 --episodes 2000 --seeds 0 1
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

from subgoal.experiments.config import parse_set
from subgoal.experiments.runs.trainer import Trainer
from subgoal.experiments.setup import resolve_config

VARIANTS = {
    "128x4 raw": ["agent.q.hidden=[128,128,128,128]", "agent.q.encoding=raw"],
    "128x4 onehot": ["agent.q.hidden=[128,128,128,128]", "agent.q.encoding=onehot"],
    "256x2 raw": ["agent.q.hidden=[256,256]", "agent.q.encoding=raw"],
    "256x2 onehot": ["agent.q.hidden=[256,256]", "agent.q.encoding=onehot"],
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="Empty-15x15")
    parser.add_argument("--algo", default="ddqn-her")
    parser.add_argument("--episodes", type=int, default=2000)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--out", type=Path, default=Path("runs/bench-ddqn-variants"))
    args = parser.parse_args()
    print(f"{args.algo} on {args.env}, {args.episodes} episodes, seeds {args.seeds}; 1000-episode greedy test")
    print(f"{'variant':<14} {'success':>8} {'steps/opt':>10} {'s/1000 ep':>10}   per seed success")
    for name, sets in VARIANTS.items():
        results = []
        for seed in args.seeds:
            out = args.out / args.env / name.replace(" ", "-") / f"s{seed}"
            if (out / "test.json").is_file():
                results.append(json.loads((out / "test.json").read_text()))
                continue
            cfg = resolve_config(
                args.algo, overrides=parse_set(sets), env=args.env, seed=seed, protocol={"episodes": args.episodes}
            )
            trainer = (
                Trainer.resume(out, quiet=True)
                if (out / "config.yaml").is_file()
                else Trainer.create(cfg, out, quiet=True)
            )
            results.append(trainer.train())
        sr = [r["success_rate"] for r in results]
        so = [r["steps_over_optimal"] for r in results]
        sec = [1000 * r["wall_seconds"] / r["episodes_trained"] for r in results]
        print(
            f"{name:<14} {statistics.mean(sr):>8.3f} {statistics.mean(so):>10.3f} {statistics.median(sec):>10.1f}"
            f"   {', '.join(f'{v:.3f}' for v in sr)}",
            flush=True,
        )


if __name__ == "__main__":
    main()
