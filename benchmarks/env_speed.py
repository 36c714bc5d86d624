"""World stepping speed: one world through the Gymnasium API, the batched world at
1, 64 and 4096 episodes, and Farama minigrid's MiniGrid-FourRooms-v0, in one run.

    python benchmarks/env_speed.py [--seconds 2]

Random actions are drawn before timing; each figure is the median of 5 timed
repeats after a warm-up. Machine-dependent: compare the ratios.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import gymnasium as gym
import numpy as np

import subgoal  # noqa: F401
from subgoal.worlds import BatchedWorld, World, resolve_layout

WORLD = "FourRooms-15x15"


def median_rate(run, steps_per_call: int, seconds: float) -> float:
    run()  # warm-up
    rates = []
    for _ in range(5):
        calls, tic = 0, time.perf_counter()
        while time.perf_counter() - tic < seconds / 5:
            run()
            calls += 1
        rates.append(calls * steps_per_call / (time.perf_counter() - tic))
    return statistics.median(rates)


def single_env(env, n_steps: int = 20_000):
    actions = np.random.default_rng(0).integers(3, size=n_steps).tolist()
    env.reset(seed=0)

    def run():
        step, reset = env.step, env.reset
        for a in actions:
            _, _, terminated, truncated, _ = step(a)
            if terminated or truncated:
                reset()

    return run, n_steps


def batched(n: int):
    world = World(resolve_layout(WORLD))
    batch = BatchedWorld(world, n, seed=0)
    actions = np.random.default_rng(0).integers(3, size=(64, n)).astype(np.int32)
    k = max(1, 50_000 // n)

    def run():
        for i in range(k):
            batch.step(actions[i & 63])

    return run, k * n


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=2.0, help="timing budget per figure")
    args = parser.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, numpy {np.__version__}")
    rows = []
    env = gym.make(f"subgoal/{WORLD}-v0").unwrapped
    rows.append((f"{WORLD}: GridEnv.step (Gymnasium API)", median_rate(*single_env(env), args.seconds)))
    wrapped = gym.make(f"subgoal/{WORLD}-v0")
    rows.append((f"{WORLD}: gym.make(...) with its wrappers", median_rate(*single_env(wrapped), args.seconds)))
    for n in (1, 64, 4096):
        rows.append((f"{WORLD}: BatchedWorld, {n} episodes", median_rate(*batched(n), args.seconds)))
    try:
        import minigrid  # noqa: F401

        mg = gym.make("MiniGrid-FourRooms-v0")
        rows.append(("minigrid MiniGrid-FourRooms-v0 (gym.make)", median_rate(*single_env(mg, 2000), args.seconds)))
    except ImportError:
        rows.append(("minigrid MiniGrid-FourRooms-v0: not installed (pip install -e .[bench])", float("nan")))
    width = max(len(r[0]) for r in rows)
    for name, rate in rows:
        print(f"{name:<{width}}  {rate:>16,.0f} steps/s")


if __name__ == "__main__":
    main()
