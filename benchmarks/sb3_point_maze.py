"""The external reference for the continuous worlds: Stable-Baselines3's SAC with its
HerReplayBuffer on a Gymnasium-Robotics PointMaze, trained for a budget of environment steps and
tested on the very test draws of ``subgoal train`` (the same seed's starts and goals, the same
success rule and step limit, the same lower bound on steps).

    python benchmarks/sb3_point_maze.py --env PointMaze_Medium-v3 --steps 1000000 --seed 0 [--test-episodes 1000]

SB3's defaults except the HER options named here ('future', 4 goals a transition: the HER paper's,
and ours) and 1,000 random steps before learning (ours too). It trains on the environment's own
reset distribution (random free cells, +-0.25 cells of noise), the distribution our draws follow.
Prints one line of figures; the wall-clock is this process's, on this machine.
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym
import numpy as np

from subgoal.experiments.machine import machine
from subgoal.experiments.runs.evaluation import final_test_draws
from subgoal.worlds import resolve_layout
from subgoal.worlds.point_maze import PointMazeWorld, StepBound


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="PointMaze_UMaze-v3")
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--test-episodes", type=int, default=1000)
    args = parser.parse_args()

    import torch
    from stable_baselines3 import SAC, HerReplayBuffer

    torch.set_num_threads(1)
    world = PointMazeWorld(args.env, resolve_layout(args.env))
    env = gym.wrappers.TimeLimit(world.env, world.max_steps)  # its own copy of the maze, our step limit
    model = SAC(
        "MultiInputPolicy",
        env,
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs={"n_sampled_goal": 4, "goal_selection_strategy": "future"},
        learning_starts=1000,
        seed=args.seed,
        verbose=0,
    )
    tic = time.perf_counter()
    model.learn(total_timesteps=args.steps)
    wall = time.perf_counter() - tic

    starts, goals, _ = final_test_draws(
        PointMazeWorld(args.env, resolve_layout(args.env)), args.seed, args.test_episodes
    )
    tester = PointMazeWorld(args.env, resolve_layout(args.env))
    batch = tester.batch(len(starts))
    obs = batch.reset(starts)
    steps = np.zeros(len(starts), dtype=np.int64)
    success = np.zeros(len(starts), dtype=bool)
    active = np.arange(len(starts))
    for _ in range(tester.max_steps):
        view = {"observation": obs[active], "achieved_goal": obs[active, :2], "desired_goal": goals[active]}
        actions, _ = model.predict(view, deterministic=True)
        obs[active] = batch.step(actions, active)
        steps[active] += 1
        reached = tester.reached(obs[active, :2], goals[active])
        success[active[reached]] = True
        active = active[~reached]
        if len(active) == 0:
            break
    bound = StepBound(tester).steps(starts, goals)
    result = {
        "algo": "sb3-sac-her",
        "env": args.env,
        "seed": args.seed,
        "env_steps": args.steps,
        "test_episodes": len(starts),
        "success_rate": float(success.mean()),
        "mean_steps_success": float(steps[success].mean()) if success.any() else float("nan"),
        "steps_over_bound": float((steps[success] / bound[success]).mean()) if success.any() else float("nan"),
        "wall_seconds": round(wall, 1),
        "machine": machine(),
    }
    print(json.dumps(result))


if __name__ == "__main__":
    main()
