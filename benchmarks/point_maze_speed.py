"""PointMaze stepping speed: Gymnasium-Robotics' ``env.step`` against the harness's batched
stepping of the same MuJoCo model (``PointMassBatch``, tested equal step by step): one episode as
training steps it, and 1 and 250 episodes side by side as a test does, in one run; then one
gradient step of the continuous SAC at its defaults, against its floating-point floor.

    python benchmarks/point_maze_speed.py [--seconds 2] [--env PointMaze_Medium-v3]

Random actions; each figure is the median of 5 timed repeats after a warm-up. The floor is the
step's multiply-adds (critics: target, forward, backward and the actor's pass with its input
gradient; actor: two forwards and a backward) at the rate of a 2048² float32 product measured here.
Machine-dependent: compare the ratios.
"""

from __future__ import annotations

import argparse

import numpy as np
import torch
from env_speed import median_rate  # the timing of the grid worlds' figures
from train_speed import macs, matmul_gflops

from subgoal.experiments.machine import machine
from subgoal.learners.continuous_sac import ContinuousSACConfig, GoalSAC
from subgoal.worlds import resolve_layout
from subgoal.worlds.point_maze import PointMazeWorld


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2.0)
    parser.add_argument("--env", default="PointMaze_Medium-v3")
    args = parser.parse_args()
    world = PointMazeWorld(args.env, resolve_layout(args.env))
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, size=(100, 2))
    env = world.env
    env.reset(seed=0)

    def gym_steps():
        for a in actions:
            env.step(a)

    rows = [("env.step (Gymnasium-Robotics)", median_rate(gym_steps, len(actions), args.seconds))]
    one = world.batch(1)
    one.reset(world.sample_start_goal(rng, 1)[0])
    single = actions.astype(np.float32)

    def stepped_one():
        for a in single:
            one.step_one(a)

    rows.append(("PointMassBatch.step_one (training)", median_rate(stepped_one, len(single), args.seconds)))
    for n in (1, 250):
        batch = world.batch(n)
        batch.reset(world.sample_start_goal(rng, n)[0])
        block = rng.uniform(-1, 1, size=(10, n, 2))

        def batched(block=block, batch=batch):
            for a in block:
                batch.step(a)

        rows.append((f"PointMassBatch, {n} episodes", median_rate(batched, 10 * n, args.seconds)))
    print(f"{args.env} on {machine()}, one core")
    base = rows[0][1]
    for name, rate in rows:
        print(f"{name:<32} {rate:>12,.0f} steps/s  {1e6 / rate:7.1f} us/step  x{rate / base:.1f}")
    sac_step(world, rng, args.seconds)


def sac_step(world: PointMazeWorld, rng: np.random.Generator, seconds: float) -> None:
    torch.set_num_threads(1)
    cfg = ContinuousSACConfig()
    n_in = world.features(np.zeros((1, 4)), np.zeros((1, 2))).shape[1]
    sac = GoalSAC(n_in, 2, cfg, rng)
    for _ in range(4 * cfg.batch_size):
        x, next_x = rng.standard_normal((2, n_in)).astype(np.float32)
        sac.store(x, rng.uniform(-1, 1, 2).astype(np.float32), -1.0, next_x, False)
    seconds_a_step = 1 / median_rate(lambda: sac.update(1), 1, seconds)
    flops = 2 * cfg.batch_size * (6 * macs(sac.critics) + 4 * macs(sac.actor))
    limit = matmul_gflops()
    print(
        f"SAC gradient step {cfg.hidden}, minibatch {cfg.batch_size}: {seconds_a_step * 1e3:.2f} ms, "
        f"~{flops / 1e9:.2f} GFLOP, floor {flops / limit / 1e6:.2f} ms at {limit:.0f} GFLOP/s, "
        f"x{seconds_a_step * limit * 1e9 / flops:.2f} the floor"
    )


if __name__ == "__main__":
    main()
