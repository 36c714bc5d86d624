"""Train RCVL, load the run back, and walk one episode of the Gymnasium environment with it.

python examples/train_and_roll_out.py --episodes 2000 --out runs/example-rcvl
python examples/train_and_roll_out.py --env my-map.txt     # any world name or map file
"""

from __future__ import annotations

import argparse

import gymnasium as gym

import subgoal
from subgoal.worlds import register_world


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=2000)
    parser.add_argument("--out", default="runs/example-rcvl")
    parser.add_argument("--env", default="FourRooms-15x15")
    args = parser.parse_args()

    subgoal.train("rcvl", args.env, episodes=args.episodes, seed=0, out=args.out, overwrite=True)
    run = subgoal.load(args.out)
    print(run)
    print(run.metrics[["episode", "env_steps", "success_rate"]].tail(3).to_string(index=False))
    print("final test:", {k: run.test[k] for k in ("success_rate", "steps_over_optimal")})

    env = gym.make(register_world(args.env))
    obs, _ = env.reset(seed=1)
    run.reset()
    steps, terminated, truncated = 0, False, False
    while not (terminated or truncated):
        obs, _, terminated, truncated, _ = env.step(run.act(obs))
        steps += 1
    print(f"rolled out: {'reached the goal' if terminated else 'timed out'} in {steps} steps")


if __name__ == "__main__":
    main()
