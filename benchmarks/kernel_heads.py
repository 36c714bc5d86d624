"""The twin critics' one-unit heads: each member's matrix-vector product against one batched product
with a single output column, part by part and in whole gradient steps, in one run.

    python benchmarks/kernel_heads.py [--seconds 2] [--episodes 300]

A head of ``k`` stacked networks (the twin critics: k = 2) takes three products a step: the
forward pass, the weight gradient and the input gradient. ``MLPKernel`` runs them member by member
as matrix-vector products (the input gradient as an outer product) because torch's batched product
is slow when the output has one column; this prints both ways for the heads of the continuous SAC
(256 wide) and of RCVL's high-level SAC (128 wide), then one whole gradient step of each learner
with the heads run each way (the batched way by switching the kernel's choice off), alternating the
two ways three times (the median of each). Each timing is the median of 5 timed repeats after a
warm-up, one torch thread; the ratio is batched / per member. Machine-dependent: compare the ratios.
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


def head_products(k: int, width: int) -> dict[str, tuple]:
    """The three products of a one-unit head, (batched, per member), on random operands."""
    h, d = torch.randn(k, BATCH, width).relu(), torch.randn(k, BATCH, 1)
    w, b = torch.randn(k, width, 1), torch.randn(k, 1, 1)
    out, w_grad, in_grad = torch.empty(k, BATCH, 1), torch.empty(k, width, 1), torch.empty(k, BATCH, width)

    def forward_each():
        for j in range(k):
            torch.addmv(b[j, 0], h[j], w[j, :, 0], out=out[j, :, 0])

    def weight_grad_each():
        for j in range(k):
            torch.mv(h[j].t(), d[j, :, 0], out=w_grad[j, :, 0])

    return {
        "forward": (lambda: torch.baddbmm(b, h, w, out=out), forward_each),
        "weight gradient": (lambda: torch.bmm(h.transpose(1, 2), d, out=w_grad), weight_grad_each),
        "input gradient": (
            lambda: torch.bmm(d, w.transpose(1, 2), out=in_grad),
            lambda: torch.mul(d, w.transpose(1, 2), out=in_grad),
        ),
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

    print(f"{machine()}, one torch thread, minibatch {BATCH}")
    print("| head | product | batched us | per member us | ratio |")
    print("|---|---|---|---|---|")
    for name, k, width in (("continuous SAC critics", 2, 256), ("RCVL high-level critics", 2, 128)):
        for part, (batched, each) in head_products(k, width).items():
            a, b = us(batched), us(each)
            print(f"| {name} ({k} x {width} -> 1) | {part} | {a:.0f} | {b:.0f} | {a / b:.2f}x |")

    steps = {
        "continuous SAC (256, 256)": continuous_step(np.random.default_rng(0)),
        "RCVL high-level SAC": high_level_step(args.episodes),
    }
    print("| gradient step | heads batched ms | heads per member ms | ratio |")
    print("|---|---|---|---|")
    for name, step in steps.items():
        batched, each = [], []
        for _ in range(3):  # the two ways in turn, so that a change of load hits both
            with mock.patch.object(MLPKernel, "_single_output", lambda self, w: False):
                batched.append(us(step) / 1e3)
            each.append(us(step) / 1e3)
        batched, each = statistics.median(batched), statistics.median(each)
        print(f"| {name} | {batched:.2f} | {each:.2f} | {batched / each:.2f}x |")


if __name__ == "__main__":
    main()
