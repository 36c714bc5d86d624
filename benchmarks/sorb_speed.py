"""Where a SoRB evaluation's time goes: weighing the graph, its shortest paths, the plans and the walk.

    python benchmarks/sorb_speed.py [--env FourRooms-15x15] [--episodes 500] [--tests 50] [--seconds 10]

Trains SoRB for ``--episodes`` (seed 0, its defaults sized to the world), then times one evaluation
of ``--tests`` greedy episodes part by part, each the median of 5 timed repeats after a warm-up
(``--seconds`` a part, as the other speed benchmarks time): the graph's leg weights
(every node pair through the low level) with the numpy copy of the weights that acting uses
(``expected_steps``) and with the torch path the planner uses (``expected_steps_in_bulk``), their
largest difference and the edges on which they disagree, against the weighing's floor (its
multiply-adds at the rate of a 2048² float32 product measured here); then the all-pairs shortest
paths and the whole evaluation. One torch thread. Machine-dependent: compare the ratios.
"""

from __future__ import annotations

import argparse

import numpy as np
import torch
from env_speed import median_rate  # the timing of the other speed figures
from train_speed import macs, matmul_gflops

from subgoal.algorithms import build_algorithm
from subgoal.experiments.machine import machine
from subgoal.experiments.runs.trainer import make_world
from subgoal.experiments.setup import resolve_config
from subgoal.hierarchy.waypoint_graph import WaypointGraph


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="FourRooms-15x15")
    parser.add_argument("--episodes", type=int, default=500, help="training episodes before timing")
    parser.add_argument("--tests", type=int, default=50, help="greedy episodes of the timed evaluation")
    parser.add_argument("--seconds", type=float, default=10.0, help="timing budget of each part")
    args = parser.parse_args()

    def seconds_a_call(run) -> float:
        return 1 / median_rate(run, 1, args.seconds)

    torch.set_num_threads(1)
    cfg = resolve_config("sorb", env=args.env)
    world, _ = make_world(cfg)
    algo = build_algorithm("sorb", world, cfg.agent, 0)
    for e in range(args.episodes):
        algo.train_episode(e)
    nodes = algo._nodes(np.random.default_rng(0))
    n = len(nodes)
    poses, goals = np.repeat(nodes, n), np.tile(world.goal_of_pose(nodes), n)
    low = algo.q
    per_call = low.expected_steps(poses, goals)
    in_bulk = low.expected_steps_in_bulk(poses, goals)
    max_dist = cfg.agent.max_dist
    flipped = int(np.sum((per_call <= max_dist) != (in_bulk <= max_dist)))
    numpy_s = seconds_a_call(lambda: low.expected_steps(poses, goals))
    bulk_s = seconds_a_call(lambda: low.expected_steps_in_bulk(poses, goals))
    flops = 2 * macs(low.q) * len(poses)
    floor_s = flops / (matmul_gflops() * 1e9)
    legs = in_bulk.reshape(n, n)
    edges = WaypointGraph(legs, max_dist).edges
    paths_s = seconds_a_call(lambda: WaypointGraph(legs, max_dist))
    draws = np.random.default_rng(1)
    starts, test_goals = world.sample_start_goal(draws, args.tests)
    test_s = seconds_a_call(lambda: algo.test(starts, test_goals, np.random.default_rng(2)))

    print(
        f"{machine()}; {args.env}, {n} nodes ({len(poses):,} pairs), max_dist {max_dist:g}, "
        f"after {args.episodes} training episodes"
    )
    print("| part | seconds | against the floor |")
    print("|---|---|---|")
    print(f"| graph weights, numpy copy (expected_steps) | {numpy_s:.3f} | {numpy_s / floor_s:.2f}x |")
    print(f"| graph weights, torch chunks (expected_steps_in_bulk) | {bulk_s:.3f} | {bulk_s / floor_s:.2f}x |")
    print(f"| their floor ({flops / 1e9:.1f} GFLOP) | {floor_s:.3f} | 1.00x |")
    print(f"| all-pairs shortest paths ({edges:,} edges) | {paths_s:.3f} | – |")
    print(f"| one evaluation of {args.tests} episodes, all included | {test_s:.3f} | – |")
    print(
        f"numpy / torch: {numpy_s / bulk_s:.2f}x; largest difference {np.abs(per_call - in_bulk).max():.2e} steps; "
        f"edges cut differently at max_dist: {flipped} of {len(poses):,} pairs"
    )


if __name__ == "__main__":
    main()
