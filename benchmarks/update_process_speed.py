"""One run on two cores: training episodes with the low level's gradient steps in the run's own
process and in an update process beside it (``protocol.update_process``), same seed.

    python benchmarks/update_process_speed.py [--algo rcvl] [--env FourRooms-15x15] [--blocks 8]

Builds the same agent twice, warms both up, then trains them in alternating blocks of
``--block`` episodes (so that a change of load on the machine hits both alike) and prints the
median ms per episode of each, their ratio, the implied minutes per 25k episodes (evaluations
excluded) and whether the two agents still have identical low-level weights. Run it with both
cores free: the update process needs the second core.
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch

from subgoal.algorithms import build_algorithm
from subgoal.experiments.runs.trainer import make_world
from subgoal.experiments.setup import resolve_config


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--algo", default="rcvl", choices=["rcvl", "lrgp", "rcrl"])
    parser.add_argument("--env", default="FourRooms-15x15")
    parser.add_argument("--warmup", type=int, default=300)
    parser.add_argument("--block", type=int, default=50)
    parser.add_argument("--blocks", type=int, default=8)
    args = parser.parse_args()
    torch.set_num_threads(1)
    cfg = resolve_config(args.algo, env=args.env)
    agents = {}
    for name in ("one process", "update process"):
        agents[name] = build_algorithm(args.algo, make_world(cfg)[0], cfg.agent, 0)
    agents["update process"].start_update_process(1)
    times: dict[str, list[float]] = {name: [] for name in agents}
    # torch's generator is one per process: each agent keeps its own (both start from the seed's)
    torch_rng = {name: torch.get_rng_state() for name in agents}
    warmup_blocks = -(-args.warmup // args.block)
    try:
        for block in range(warmup_blocks + args.blocks):
            for name, agent in agents.items():
                torch.set_rng_state(torch_rng[name])
                tic = time.perf_counter()
                for ep in range(block * args.block, (block + 1) * args.block):
                    agent.train_episode(ep)
                if block >= warmup_blocks:
                    times[name].append(1000 * (time.perf_counter() - tic) / args.block)
                torch_rng[name] = torch.get_rng_state()
        same = all(torch.equal(a, b) for a, b in zip(*(agent.learners.low.q.parameters() for agent in agents.values())))
    finally:
        agents["update process"].close()
    alone, beside = (statistics.median(times[name]) for name in agents)
    print(
        f"{args.algo} on {args.env}: {args.blocks} blocks of {args.block} episodes after "
        f"{warmup_blocks * args.block} of warm-up, 1 torch thread each, median ms per training episode:"
    )
    for name, ms in zip(agents, (alone, beside)):
        print(f"  {name:15s} {ms:6.1f} ms = {ms * 25 / 60:5.1f} min per 25k episodes (evaluations excluded)")
    print(f"  speed-up {alone / beside:.2f}x; identical low-level weights: {same}")


if __name__ == "__main__":
    main()
