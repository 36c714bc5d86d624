"""Where a hierarchical episode's gradient steps spend their time, op by op, and whether the
two learners' updates gain from running in two threads of one process.

    python benchmarks/update_profile.py [--algo rcvl] [--warmup 300] [--episodes 20]

After a warm-up of training episodes, profiles ``--episodes`` episodes' worth of updates (the
high-level SAC's and the low-level DDQN's) with the torch profiler and prints the ops that take
the most self time; then times the same updates run one after the other and with the DDQN's in
a second thread (1 torch thread each), medians of 5.
"""

from __future__ import annotations

import argparse
import statistics
import time
from concurrent.futures import ThreadPoolExecutor

import torch
from torch.profiler import ProfilerActivity, profile

from subgoal.algorithms import build_algorithm
from subgoal.experiments.setup import resolve_config
from subgoal.experiments.trainer import make_world


def median_ms(fn, episodes: int) -> float:
    times = []
    for _ in range(5):
        tic = time.perf_counter()
        for _ in range(episodes):
            fn()
        times.append((time.perf_counter() - tic) / episodes)
    return 1000 * statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--algo", default="rcvl", choices=["rcvl", "lrgp", "rcrl"])
    parser.add_argument("--env", default="FourRooms-15x15")
    parser.add_argument("--warmup", type=int, default=300)
    parser.add_argument("--episodes", type=int, default=20)
    args = parser.parse_args()
    torch.set_num_threads(1)
    cfg = resolve_config(args.algo, env=args.env)
    algo = build_algorithm(args.algo, make_world(cfg), cfg.agent, 0)
    for ep in range(args.warmup):
        algo.train_episode(ep)

    def one_after_the_other():
        algo.high.update()
        algo.low.update()

    with profile(activities=[ProfilerActivity.CPU]) as prof:
        for _ in range(args.episodes):
            one_after_the_other()
    print(prof.key_averages().table(sort_by="self_cpu_time_total", row_limit=15))

    pool = ThreadPoolExecutor(1, initializer=torch.set_num_threads, initargs=(1,))

    def in_two_threads():
        low = pool.submit(algo.low.update)
        algo.high.update()
        low.result()

    seq = median_ms(one_after_the_other, args.episodes)
    par = median_ms(in_two_threads, args.episodes)
    print(f"updates of one episode: {seq:.1f} ms one after the other, {par:.1f} ms in two threads ({seq / par:.2f}x)")


if __name__ == "__main__":
    main()
