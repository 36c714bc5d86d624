"""Where a hierarchical training episode spends its time (RCVL, LRGP or RCRL).

    python benchmarks/hierarchy_speed.py --algo rcvl --episodes 400 [--env FourRooms-15x15]

Trains for a warm-up, then times ``--episodes`` training episodes with each part
measured separately: the episode itself (acting, proposals, low runs), the
end-of-episode relabelling (vicinity, Monte-Carlo tuples, hindsight), the
low level's updates (DDQN; SAC on a continuous world) and the high-level SAC updates. Prints ms per episode,
the share of each part and the implied seconds per 1000 episodes (evaluations
excluded; they add about 1 ms per training episode). Then the floor of the updates: their
multiply-adds counted from the networks' shapes, at the float32 rate of a 2048² product measured
in the same run; no code, however fused, runs them faster on one core.

With ``--ops``, first profiles 20 episodes' worth of updates (SAC's and DDQN's) with the torch
profiler, prints the ops that take the most self time, and times the same updates one after the
other against the DDQN's in a second thread of the process (1 torch thread each), medians of 5.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections import defaultdict
from concurrent.futures import ThreadPoolExecutor

import torch
from train_speed import macs, matmul_gflops, step_flops  # this folder: the scripts run as files

from subgoal.algorithms import build_algorithm
from subgoal.experiments.runs.trainer import make_world
from subgoal.experiments.setup import resolve_config


def sac_step_flops(high) -> tuple[float, float]:
    """FLOPs of one critic step and of one policy step of the high SAC. A pass backward costs two
    forward (weights and inputs); a critic step runs the twin critics forward and back; a policy step
    the actor forward and back, the critics forward and back to their inputs, V forward and back.
    The V target on s', which Monte-Carlo tuples skip, is not counted."""
    critics, actor, v = macs(high.critics), macs(high.actor), macs(high.v)
    batch = high.cfg.batch_size
    return 2 * batch * critics * 3, 2 * batch * (3 * actor + 2 * critics + 3 * v)


def low_step_flops(low) -> float:
    """FLOPs of one gradient step of the low level: the grid worlds' DDQN (``step_flops``) or the
    continuous worlds' SAC (critics: target, forward, backward and the actor's pass with its input
    gradient; actor: two forwards and a backward, as ``point_maze_speed.py`` counts it)."""
    if hasattr(low, "q"):
        return step_flops(low)
    return 2 * low.cfg.batch_size * (6 * macs(low.sac.critics) + 4 * macs(low.sac.actor))


def run_flops(algo) -> tuple[float, float]:
    """FLOPs of every gradient step a trained agent took, (low or flat DDQN, high SAC)."""
    if not algo.hierarchical:
        return algo.q.gradient_steps * step_flops(algo.q), 0.0
    low, high = algo.learners.low, algo.learners.high
    critic_step, policy_step = sac_step_flops(high)
    policy_steps = -(-high.gradient_steps // high.cfg.policy_every)  # the first of every policy_every
    low_steps = low.gradient_steps if hasattr(low, "q") else low.sac.gradient_steps
    return low_steps * low_step_flops(low), high.gradient_steps * critic_step + policy_steps * policy_step


def timed(table: dict, name: str, fn):
    def wrapper(*args, **kwargs):
        tic = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            table[name] += time.perf_counter() - tic

    return wrapper


def median_ms(fn, repeats: int) -> float:
    times = []
    for _ in range(5):
        tic = time.perf_counter()
        for _ in range(repeats):
            fn()
        times.append((time.perf_counter() - tic) / repeats)
    return 1000 * statistics.median(times)


def profile_updates(algo, episodes: int = 20) -> None:
    from torch.profiler import ProfilerActivity, profile

    high, low = algo.learners.high, algo.learners.low

    def one_after_the_other():
        high.update()
        low.update()

    with profile(activities=[ProfilerActivity.CPU]) as prof:
        for _ in range(episodes):
            one_after_the_other()
    print(prof.key_averages().table(sort_by="self_cpu_time_total", row_limit=15))
    pool = ThreadPoolExecutor(1, initializer=torch.set_num_threads, initargs=(1,))

    def in_two_threads():
        low_steps = pool.submit(low.update)
        high.update()
        low_steps.result()

    seq, par = median_ms(one_after_the_other, episodes), median_ms(in_two_threads, episodes)
    print(f"updates of one episode: {seq:.1f} ms one after the other, {par:.1f} ms in two threads ({seq / par:.2f}x)\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--algo", default="rcvl", choices=["rcvl", "lrgp", "rcrl"])
    parser.add_argument("--env", default="FourRooms-15x15")
    parser.add_argument("--preset", default="default")
    parser.add_argument("--episodes", type=int, default=400)
    parser.add_argument("--warmup", type=int, default=300)
    parser.add_argument("--ops", action="store_true", help="also profile the updates op by op, and in two threads")
    args = parser.parse_args()
    torch.set_num_threads(1)
    cfg = resolve_config(args.algo, preset=args.preset, env=args.env)
    algo = build_algorithm(args.algo, make_world(cfg)[0], cfg.agent, 0)
    for ep in range(args.warmup):
        algo.train_episode(ep)
    if args.ops:
        profile_updates(algo)
    parts: dict[str, float] = defaultdict(float)
    learners = algo.learners
    algo.runner.run = timed(parts, "episode (acting, proposals, low runs)", algo.runner.run)
    learners.store = timed(parts, "relabelling (Monte Carlo, HER)", learners.store)
    algo.proposer.observe = timed(parts, "proposer's memory (vicinity, allowed goals)", algo.proposer.observe)
    low_kind = "DDQN" if hasattr(learners.low, "q") else "continuous SAC"
    learners.low.update_async = timed(parts, f"low {low_kind} updates", learners.low.update_async)
    learners.high.update = timed(parts, "high SAC updates (5 critic, actor/V per policy_every)", learners.high.update)
    steps = 0
    flops_before = run_flops(algo)
    tic = time.perf_counter()
    for ep in range(args.warmup, args.warmup + args.episodes):
        steps += algo.train_episode(ep).steps
    total = time.perf_counter() - tic
    per = 1000 * total / args.episodes
    print(
        f"{args.algo} --preset {args.preset} on {args.env}: {args.episodes} episodes after {args.warmup} of warm-up, "
        f"{steps / args.episodes:.1f} env steps per episode, 1 torch thread"
    )
    print(
        f"{per:.1f} ms per training episode = {per:.0f} s per 1000 episodes "
        f"({per * 25:.0f} s = {per * 25 / 60:.1f} min for 25k, evaluations excluded)"
    )
    for name, seconds in sorted(parts.items(), key=lambda kv: -kv[1]):
        print(f"  {100 * seconds / total:5.1f}%  {1000 * seconds / args.episodes:6.2f} ms  {name}")
    rest = total - sum(parts.values())
    print(f"  {100 * rest / total:5.1f}%  {1000 * rest / args.episodes:6.2f} ms  other")
    low_flops, high_flops = ((after - before) / args.episodes for after, before in zip(run_flops(algo), flops_before))
    rate = matmul_gflops() * 1e9
    floor = 1000 * (low_flops + high_flops) / rate
    print(
        f"floor of the updates: {(low_flops + high_flops) / 1e9:.2f} GFLOP per episode (low {low_flops / 1e9:.2f}, "
        f"high {high_flops / 1e9:.2f}) at {rate / 1e9:.1f} GFLOP/s (2048² product, 1 thread) = {floor:.1f} ms per "
        f"episode, {floor * 25:.0f} s for 25k on one core, {floor * 12.5:.0f} s split over two"
    )


if __name__ == "__main__":
    main()
