"""Episodes to the first protocol evaluation at or above a bar, for candidate settings of an
algorithm: how a schedule (exploration, update rate, replay start) is chosen without a test.

    python benchmarks/episodes_to_bar.py [--algo rcvl] [--env FourRooms-15x15] [--seeds 10 11]
        [--episodes 5000] [--bar 0.97] [--set KEY=VALUE ...] [--candidate NAME=KEY=VALUE,KEY=VALUE ...]

Each candidate trains from scratch on each seed for ``--episodes`` (one process, the low level's
steps in it) and is judged on its protocol evaluations (50 greedy episodes every 50 on the
evaluation stream, never the test's draws); the seeds should be ones no reported row uses. Printed
per candidate and seed: the episodes (and environment steps) to the first evaluation at or above
0.9 and at or above the bar, the mean evaluation success over the last 1,000 episodes and the
training wall-clock; then each candidate's median episodes to the bar. ``defaults`` (no override)
is always the first candidate; ``--set`` changes the base every candidate starts from (a candidate's
own keys win).
"""

from __future__ import annotations

import argparse
import csv
import statistics
import tempfile
from pathlib import Path

from subgoal.experiments.config import parse_set
from subgoal.experiments.machine import machine
from subgoal.experiments.runs.trainer import Trainer
from subgoal.experiments.setup import resolve_config


def first_at(rows: list[dict], bar: float) -> dict | None:
    return next((r for r in rows if float(r["success_rate"]) >= bar), None)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--algo", default="rcvl")
    parser.add_argument("--env", default="FourRooms-15x15")
    parser.add_argument("--seeds", type=int, nargs="+", default=[10, 11])
    parser.add_argument("--episodes", type=int, default=5000)
    parser.add_argument("--bar", type=float, default=0.97)
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="the base of every candidate")
    parser.add_argument("--candidate", action="append", default=[], metavar="NAME=KEY=VALUE,KEY=VALUE")
    args = parser.parse_args()
    candidates = {"defaults": []}
    for text in args.candidate:
        name, _, sets = text.partition("=")
        candidates[name] = sets.split(",")
    print(f"{args.algo} on {args.env}, {args.episodes} episodes, seeds {args.seeds}, {machine()}")
    bar = args.bar
    print(f"| candidate | seed | episodes to 0.9 | episodes to {bar} | env steps to {bar} | last 1k eval | wall s |")
    print("|---|---|---|---|---|---|---|")
    medians = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, sets in candidates.items():
            reached = []
            for seed in args.seeds:
                cfg = resolve_config(
                    args.algo,
                    env=args.env,
                    seed=seed,
                    episodes=args.episodes,
                    overrides=parse_set(
                        [*args.set, *sets, "protocol.update_process=false", "protocol.test_episodes=10"]
                    ),
                )
                out = Path(tmp) / f"{name}-s{seed}"
                Trainer.create(cfg, out, quiet=True).train()
                rows = list(csv.DictReader((out / "metrics.csv").open()))
                nine, hit = first_at(rows, 0.9), first_at(rows, args.bar)
                tail = [float(r["success_rate"]) for r in rows if int(r["episode"]) > args.episodes - 1000]
                reached.append(int(hit["episode"]) if hit else float("inf"))
                cells = [nine["episode"] if nine else "–", *((hit["episode"], hit["env_steps"]) if hit else ("–", "–"))]
                tail_mean, wall = statistics.mean(tail), rows[-1]["wall_seconds"]
                print(f"| {name} | {seed} | {' | '.join(map(str, cells))} | {tail_mean:.3f} | {wall} |", flush=True)
            medians[name] = statistics.median(reached)
    for name, median in medians.items():
        print(f"{name}: median episodes to {args.bar} {median:g}")


if __name__ == "__main__":
    main()
