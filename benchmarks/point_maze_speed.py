"""PointMaze stepping speed: Gymnasium-Robotics' ``env.step`` against the harness's batched
stepping of the same MuJoCo model (``PointMassBatch``, tested equal step by step): one episode as
training steps it, and 1 and 250 episodes side by side as a test does, in one run.

    python benchmarks/point_maze_speed.py [--seconds 2] [--env PointMaze_Medium-v3]

Random actions; each figure is the median of 5 timed repeats after a warm-up. Machine-dependent:
compare the ratios.
"""

from __future__ import annotations

import argparse

import numpy as np
from env_speed import median_rate  # the timing of the grid worlds' figures

from subgoal.experiments.machine import machine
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


if __name__ == "__main__":
    main()
