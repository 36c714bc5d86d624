"""The external reference for the continuous worlds: Stable-Baselines3's SAC with its
HerReplayBuffer on a Gymnasium-Robotics PointMaze, trained for a budget of environment steps and
tested on the very test draws of ``subgoal train`` (the same seed's starts and goals, the same
success rule and step limit, the same lower bound on steps).

    python benchmarks/sb3_point_maze.py --env PointMaze_Medium-v3 --steps 1000000 --seed 0 [--test-episodes 1000]
        [--out FILE]
    python benchmarks/sb3_point_maze.py --table FOLDER

SB3's defaults except the HER options named here ('future', 4 goals a transition: the HER paper's,
and ours) and 1,000 random steps before learning (ours too). It trains on the environment's own
reset distribution (random free cells, +-0.25 cells of noise), the distribution our draws follow.
Prints one line of figures, and with ``--out`` also writes them to FILE (the archive keeps them
under results/runs/sb3); the wall-clock is this process's, on this machine. ``--table`` prints the
results archived in FOLDER as a markdown table, each world's seeds and their mean, for the results
pages.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from subgoal.experiments.files import atomic_write_json, read_json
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
    parser.add_argument("--out", type=Path, help="also write the figures to this JSON file")
    parser.add_argument("--table", type=Path, metavar="FOLDER", help="print the archived results in FOLDER")
    args = parser.parse_args()
    if args.table:
        print_table(args.table)
        return

    import torch
    from stable_baselines3 import SAC, HerReplayBuffer
    from stable_baselines3.common.callbacks import BaseCallback

    class StepsBar(BaseCallback):
        """A tqdm bar of environment steps on stderr (SB3's own bar needs ``rich``); it reads
        the step count only, so the run is the same with or without it."""

        def __init__(self, total: int, desc: str):
            super().__init__()
            self.bar = tqdm(total=total, desc=desc, unit="step", unit_scale=True, dynamic_ncols=True)

        def _on_step(self) -> bool:
            self.bar.update(self.num_timesteps - self.bar.n)
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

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
    model.learn(total_timesteps=args.steps, callback=StepsBar(args.steps, f"sb3-sac-her {args.env} seed {args.seed}"))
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
    if args.out:
        atomic_write_json(args.out, result)


def print_table(folder: Path) -> None:
    """The archived results of ``folder``: a row per world and seed, then each world's mean."""
    results = sorted((read_json(p) for p in folder.glob("*.json")), key=lambda r: (r["env"], r["seed"]))
    print("| world | seed | environment steps | test success | steps / bound (successes) | wall s | machine |")
    print("|---|---|---|---|---|---|---|")
    for env in sorted({r["env"] for r in results}):
        rows = [r for r in results if r["env"] == env]
        for r in rows:
            ratio = r["steps_over_bound"]
            ratio = "–" if ratio != ratio else f"{ratio:.2f}x"  # NaN: no episode succeeded
            print(
                f"| {env} | {r['seed']} | {r['env_steps']:,} | {r['success_rate']:.3f} | "
                f"{ratio} | {r['wall_seconds']:.0f} | {r['machine']} |"
            )
        if len(rows) > 1:
            success = statistics.mean(r["success_rate"] for r in rows)
            print(f"| {env} | mean of {len(rows)} | | {success:.3f} | | | |")


if __name__ == "__main__":
    main()
