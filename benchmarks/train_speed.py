"""Training speed of DDQN+HER and how close one gradient step comes to the machine's
floating-point limit, in one run.

    python benchmarks/train_speed.py [--episodes 300] [--env FourRooms-15x15]

Prints: the float32 rate of a large matrix product (the limit), the time of one
gradient step (batch 256) with its FLOP count and ratio to that limit, for 1
and 2 torch threads; then episodes/s and gradient steps/s of real DDQN+HER
training, and where an episode's time goes. The last line, ``limit ratio: R``, is R = one
gradient step / the floating-point limit, both measured here with one torch thread.
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch

from subgoal.algorithms import build_algorithm
from subgoal.experiments.runs.trainer import make_world
from subgoal.experiments.setup import resolve_config
from subgoal.learners.networks import EnsembleMLP


def matmul_gflops(n: int = 2048, repeats: int = 7) -> float:
    a, b = torch.randn(n, n), torch.randn(n, n)
    a @ b
    times = []
    for _ in range(repeats):
        tic = time.perf_counter()
        a @ b
        times.append(time.perf_counter() - tic)
    return 2 * n**3 / statistics.median(times) / 1e9


def macs(net: torch.nn.Module) -> int:
    """Multiply-adds of one sample through ``net``'s linear layers (an ensemble's members summed)."""
    if isinstance(net, EnsembleMLP):
        return sum(w.numel() for w in net.weights)
    return sum(m.in_features * m.out_features for m in net.modules() if isinstance(m, torch.nn.Linear))


def step_flops(agent) -> float:
    """FLOPs of one gradient step: online forward with backward (x3), online and target on s'."""
    return 2 * macs(agent.q) * agent.cfg.batch_size * (1 + 2 + 1 + 1)


def time_gradient_steps(agent, n: int = 200) -> float:
    for _ in range(20):
        agent.steps.gradient_step(agent.buffer.sample(agent.rng, agent.cfg.batch_size))
    times = []
    for _ in range(5):
        tic = time.perf_counter()
        for _ in range(n // 5):
            agent.steps.gradient_step(agent.buffer.sample(agent.rng, agent.cfg.batch_size))
        times.append((time.perf_counter() - tic) / (n // 5))
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="FourRooms-15x15")
    parser.add_argument("--episodes", type=int, default=300)
    parser.add_argument("--hidden", default="128,128,128,128")
    args = parser.parse_args()
    hidden = [int(h) for h in args.hidden.split(",")]
    cfg = resolve_config("ddqn-her", env=args.env, agent={"q": {"hidden": hidden}})
    world, _ = make_world(cfg)

    print(f"network {hidden}, encoding {cfg.agent.q.encoding}, batch {cfg.agent.q.batch_size}")
    ratios = {}
    for threads in (1, 2):
        torch.set_num_threads(threads)
        algo = build_algorithm("ddqn-her", world, cfg.agent, 0)
        for ep in range(30):
            algo.train_episode(ep)
        limit = matmul_gflops()
        step = time_gradient_steps(algo.q)
        flops = step_flops(algo.q)
        floor = flops / (limit * 1e9)
        ratios[threads] = step / floor
        print(
            f"threads {threads}: matmul {limit:6.1f} GFLOP/s | gradient step {step * 1e3:6.3f} ms "
            f"({flops / 1e6:.0f} MFLOP, limit {floor * 1e3:.3f} ms, ratio {step / floor:.2f})"
        )

    torch.set_num_threads(1)
    algo = build_algorithm("ddqn-her", world, cfg.agent, 0)
    update_time = 0.0
    original_update = algo.q.update

    def timed_update(*a, **k):
        nonlocal update_time
        tic = time.perf_counter()
        out = original_update(*a, **k)
        update_time += time.perf_counter() - tic
        return out

    algo.q.update = timed_update
    steps = 0
    tic = time.perf_counter()
    for ep in range(args.episodes):
        steps += algo.train_episode(ep).steps
    total = time.perf_counter() - tic
    grad_steps = args.episodes * cfg.agent.q.updates_per_episode
    print(
        f"training ({args.env}, 1 thread, {args.episodes} episodes, {steps / args.episodes:.1f} env steps/episode): "
        f"{args.episodes / total:.1f} episodes/s, {grad_steps / update_time:.0f} gradient steps/s; "
        f"time in gradient steps {100 * update_time / total:.0f}%, acting and relabelling "
        f"{100 * (1 - update_time / total):.0f}%"
    )
    print(f"limit ratio: {ratios[1]:.2f}")


if __name__ == "__main__":
    main()
