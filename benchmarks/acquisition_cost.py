"""What preliminary acquisition (Algorithm 7) costs against the concurrent learning it precedes (thesis §5.3.2.1).

    python benchmarks/acquisition_cost.py --samples 1000 5000 10000 20000 \
        --reference results/runs/studies/rcvl-thesis/trials/rcvl-FourRooms-15x15-s2

For each sample size: RCVL as the thesis (``--preset thesis``, FourRooms-15x15, seed 0) with
``agent.preliminary.samples`` set, and only its acquisition run (``prepare``). Prints the
acquisition's wall-clock and CPU time (one torch thread; CPU time is what another process on the
core does not inflate), its environment steps and low-level gradient steps, the mean vicinity size
it leaves, and its share of the reference run's training wall-clock (a 25k-episode run without
acquisition, its test.json's ``wall_seconds``; the thesis quotes 4-7% for 20,000 samples).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import torch

from subgoal.algorithms import build_algorithm
from subgoal.experiments.files import read_json
from subgoal.experiments.runs.trainer import make_world
from subgoal.experiments.setup import resolve_config


def acquisition(samples: int, env: str, seed: int, extra: dict) -> dict:
    overrides = {"agent": {"preliminary": {"samples": samples}}}
    for key, value in extra.items():
        overrides["agent"]["preliminary"][key] = value
    cfg = resolve_config("rcvl", preset="thesis", env=env, seed=seed, overrides=overrides)
    algo = build_algorithm(cfg.algo, make_world(cfg)[0], cfg.agent, cfg.seed)
    wall, cpu = time.perf_counter(), time.process_time()
    env_steps = algo.prepare()
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    p = cfg.agent.preliminary
    return {
        "samples": samples,
        "wall": wall,
        "cpu": cpu,
        "env_steps": env_steps,
        "low_updates": samples * p.low_updates if p.low_learning else 0,
        "vicinity": algo.diagnostics()["vicinity_mean_size"],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--samples", type=int, nargs="+", default=[1000, 5000, 10000, 20000])
    parser.add_argument("--env", default="FourRooms-15x15")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--reference", type=Path, help="a finished run without acquisition: its training wall-clock")
    parser.add_argument("--flat", action="store_true", help="flat acquisition (agent.preliminary.flat=true)")
    args = parser.parse_args()
    torch.set_num_threads(1)
    reference = read_json(args.reference / "test.json") if args.reference else None
    if reference:
        print(
            f"reference: {args.reference} ({reference['episodes_trained']:,} episodes, "
            f"{reference['wall_seconds']:,.0f} s of training on {reference.get('machine', 'an unnamed machine')})"
        )
    print("| samples | wall s | CPU s | env steps | low gradient steps | mean vicinity size | share of the reference |")
    print("|---|---|---|---|---|---|---|")
    for n in args.samples:
        r = acquisition(n, args.env, args.seed, {"flat": True} if args.flat else {})
        share = f"{100 * r['wall'] / reference['wall_seconds']:.1f}%" if reference else "–"
        print(
            f"| {n:,} | {r['wall']:.1f} | {r['cpu']:.1f} | {r['env_steps']:,} | {r['low_updates']:,} "
            f"| {r['vicinity']:.1f} | {share} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
