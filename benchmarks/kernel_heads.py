"""The twin critics' one-unit heads: each member's matrix-vector product against one batched product
with a single output column, part by part and in whole gradient steps, in one run.

    python benchmarks/kernel_heads.py [--seconds 2] [--episodes 300]

A head of ``k`` stacked networks (the twin critics: k = 2) takes three products a step: the forward
pass, the weight gradient and the input gradient. ``MLPKernel`` runs them member by member as
matrix-vector products (the input gradient as an outer product) because torch's batched product is
slow when the output has one column; this runs the kernel both ways (the batched way by switching
its choice off) for one head of the continuous SAC's shape (256 wide) and of RCVL's high-level SAC
(128 wide), part by part (a part's figure includes the kernel's small bookkeeping: the bias
gradient with the weight gradient, the sum over members with the input gradient), then one whole
gradient step of each learner, alternating the two ways three times (the median of each). Each
timing is the median of 5 timed repeats after a warm-up, one torch thread; the ratio is batched /
per member. Machine-dependent: compare the ratios.
"""

from __future__ import annotations

import argparse
import statistics
from unittest import mock

import numpy as np
import torch
from env_speed import median_rate  # the timing of the other speed figures

from subgoal.algorithms import build_algorithm
from subgoal.experiments.machine import machine
from subgoal.experiments.runs.trainer import make_world
from subgoal.experiments.setup import resolve_config
from subgoal.learners.continuous_sac import ContinuousSACConfig, GoalSAC
from subgoal.learners.kernels import MLPKernel

BATCH = 256


def head_parts(k: int, width: int) -> dict[str, object]:
    """The three products of a one-unit head, run by ``MLPKernel`` on random operands."""
    w, b = torch.randn(k, width, 1), torch.randn(k, 1, 1)
    head = MLPKernel([(w, b, torch.empty_like(w), torch.empty_like(b))])
    h, d = torch.randn(k, BATCH, width).relu(), torch.randn(k, BATCH, 1)
    head.forward(h)
    return {
        "forward": lambda: head.forward(h),
        "weight gradient": lambda: head.backward(d),
        "input gradient": lambda: head.backward(d, weight_grads=False, input_grad=True),
    }


def continuous_step(rng: np.random.Generator):
    """One gradient step of the continuous SAC at its defaults (PointMaze's input width)."""
    sac = GoalSAC(8, 2, ContinuousSACConfig(), rng)
    for _ in range(4 * BATCH):
        x, next_x = rng.standard_normal((2, 8)).astype(np.float32)
        sac.store(x, rng.uniform(-1, 1, 2).astype(np.float32), -1.0, next_x, False)
    return lambda: sac.update(1)


def high_level_step(episodes: int):
    """One gradient step of RCVL's high-level SAC on FourRooms-15x15, after ``episodes`` of training."""
    cfg = resolve_config("rcvl", env="FourRooms-15x15")
    world, _ = make_world(cfg)
    algo = build_algorithm("rcvl", world, cfg.agent, 0)
    for e in range(episodes):
        algo.train_episode(e)
    return lambda: algo.learners.high.update(1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2.0, help="timing budget of each figure")
    parser.add_argument("--episodes", type=int, default=300, help="RCVL episodes before its step is timed")
    args = parser.parse_args()
    torch.set_num_threads(1)

    def us(run) -> float:
        return 1e6 / median_rate(run, 1, args.seconds)

    def both_ways(run) -> tuple[float, float]:
        """Microseconds a call with the heads batched and run member by member, the medians of
        three turns each, so that a change of load hits both."""
        batched, each = [], []
        for _ in range(3):
            with mock.patch.object(MLPKernel, "_single_output", lambda self, w: False):
                batched.append(us(run))
            each.append(us(run))
        return statistics.median(batched), statistics.median(each)

    print(f"{machine()}, one torch thread, minibatch {BATCH}")
    print("| head | product | batched us | per member us | ratio |")
    print("|---|---|---|---|---|")
    for name, k, width in (("continuous SAC critics", 2, 256), ("RCVL high-level critics", 2, 128)):
        for part, run in head_parts(k, width).items():
            a, b = both_ways(run)
            print(f"| {name} ({k} x {width} -> 1) | {part} | {a:.0f} | {b:.0f} | {a / b:.2f}x |")

    steps = {
        "continuous SAC (256, 256)": continuous_step(np.random.default_rng(0)),
        "RCVL high-level SAC": high_level_step(args.episodes),
    }
    print("| gradient step | heads batched ms | heads per member ms | ratio |")
    print("|---|---|---|---|")
    for name, step in steps.items():
        batched, each = (t / 1e3 for t in both_ways(step))
        print(f"| {name} | {batched:.2f} | {each:.2f} | {batched / each:.2f}x |")


if __name__ == "__main__":
    main()
