"""Gradient steps per second per core for 1, 3 and 5 seeds: each seed's networks stepped on their
own, against the seeds' networks stacked into one batched module (what training a study's seeds
as one ensemble would share).

    python benchmarks/ensemble_speed.py [--algo rcvl] [--env FourRooms-15x15] [--preset default]
        [--set KEY=VALUE ...] [--seconds 4] [--seeds 1 3 5] [--batch 256]

The networks are the algorithm's own, at its configuration's widths (minibatch ``--batch``, every
learner's default 256): every
``nn.Sequential`` and ``EnsembleMLP`` the agent's learners hold (RCVL: the low level's online Q,
the high level's twin critics, its state value and its actor's trunk). One step of a network is
what its learner's gradient step costs it: a forward pass over two minibatches (the sample and its
successor), a backward pass over one, and the fused AdamW update. Separate: each seed's networks
in turn. Stacked: one module of k members per network (twin critics: 2k), the same products
batched. Both run one torch thread. Before timing, the stacked members' gradients are compared
with the separate ones on the same inputs and printed (the largest absolute difference: batched
products may sum in another order).

Prints a row per seed count: the milliseconds of one step of all seeds' networks, separate and
stacked, and the gain (at one seed both are the same computation: its row shows the timing noise);
the last line is ``ensemble gain at 3 seeds: G``. Run it with both cores
free; timings of shared cores are noisy.
"""

from __future__ import annotations

import argparse

import torch
from env_speed import median_rate  # the timing of the other speed figures
from torch import nn

from subgoal.algorithms import build_algorithm
from subgoal.experiments.config import parse_set
from subgoal.experiments.machine import machine
from subgoal.experiments.runs.trainer import make_world
from subgoal.experiments.setup import resolve_config
from subgoal.learners.kernels import MLPKernel, adamw_step
from subgoal.learners.networks import EnsembleMLP


def shapes(module: nn.Module) -> list[tuple[int, tuple[int, ...], int, int]]:
    """(n_in, hidden, n_out, members) of every MLP held anywhere in ``module`` (members: 1 for an
    ``nn.Sequential``, k for an ``EnsembleMLP``)."""
    found = []
    for m in module.modules():
        if isinstance(m, EnsembleMLP):
            widths = [m.weights[0].shape[1]] + [w.shape[2] for w in m.weights]
            found.append((widths[0], tuple(widths[1:-1]), widths[-1], m.weights[0].shape[0]))
        elif isinstance(m, nn.Sequential) and all(isinstance(x, nn.Linear | nn.ReLU) for x in m):
            linears = [x for x in m if isinstance(x, nn.Linear)]
            widths = [linears[0].in_features] + [x.out_features for x in linears]
            found.append((widths[0], tuple(widths[1:-1]), widths[-1], 1))
    return found


def learner_networks(algo) -> list[tuple[int, tuple[int, ...], int, int]]:
    """The shapes of the networks ``algo``'s learners take gradient steps on (targets left out)."""
    found = []
    for module in _modules(algo, depth=4, seen=set()):
        if any(p.requires_grad for p in module.parameters()):
            found += shapes(module)
    return found


def _modules(obj, depth: int, seen: set):
    """The torch modules reachable through ``obj``'s attributes, each once."""
    if id(obj) in seen or depth < 0:
        return
    seen.add(id(obj))
    if isinstance(obj, nn.Module):
        yield obj
        return
    for value in getattr(obj, "__dict__", {}).values():
        yield from _modules(value, depth - 1, seen)


class Stepper:
    """One network's gradient steps for ``seeds`` seeds, separate or stacked."""

    def __init__(self, n_in: int, hidden: tuple[int, ...], n_out: int, members: int, seeds: int, batch: int):
        self.batch = batch
        self.separate = [EnsembleMLP(members, n_in, hidden, n_out) for _ in range(seeds)]
        self.stacked = EnsembleMLP(members * seeds, n_in, hidden, n_out)
        with torch.no_grad():  # the stacked members start as the separate networks
            for p_stacked, *p_seeds in zip(self.stacked.parameters(), *(n.parameters() for n in self.separate)):
                p_stacked.copy_(torch.cat(p_seeds))
        self.kernels = [MLPKernel.of(n) for n in self.separate]
        self.kernel = MLPKernel.of(self.stacked)
        self.opts = [torch.optim.AdamW(n.parameters(), lr=3e-4, fused=True) for n in self.separate]
        self.opt = torch.optim.AdamW(self.stacked.parameters(), lr=3e-4, fused=True)
        g = torch.Generator().manual_seed(0)
        self.x = [torch.randn(members, 2 * batch, n_in, generator=g) for _ in range(seeds)]
        self.d = [torch.randn(members, batch, n_out, generator=g) / batch for _ in range(seeds)]
        self.x_all, self.d_all = torch.cat(self.x), torch.cat(self.d)

    def gradient_gap(self) -> float:
        """The largest |stacked - separate| weight gradient on the same inputs."""
        self.kernel.forward(self.x_all)
        self.kernel.backward(self.d_all)
        gap = 0.0
        for seed, (kernel, net, x, d) in enumerate(zip(self.kernels, self.separate, self.x, self.d)):
            kernel.forward(x)
            kernel.backward(d)
            lo = seed * len(x)  # this seed's members in the stacked module
            for p, q in zip(net.parameters(), self.stacked.parameters()):
                gap = max(gap, float((p.grad - q.grad[lo : lo + len(x)]).abs().max()))
        return gap

    def step_separate(self) -> None:
        for kernel, opt, x, d in zip(self.kernels, self.opts, self.x, self.d):
            kernel.forward(x)
            kernel.backward(d)
            adamw_step(opt)

    def step_stacked(self) -> None:
        self.kernel.forward(self.x_all)
        self.kernel.backward(self.d_all)
        adamw_step(self.opt)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--algo", default="rcvl")
    parser.add_argument("--env", default="FourRooms-15x15")
    parser.add_argument("--preset", default="default")
    parser.add_argument("--seconds", type=float, default=4.0, help="timing of each figure (5 windows)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 3, 5])
    parser.add_argument("--batch", type=int, default=256, help="minibatch of every network's step")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a configuration override")
    args = parser.parse_args()
    torch.set_num_threads(1)
    cfg = resolve_config(args.algo, env=args.env, seed=0, preset=args.preset, overrides=parse_set(args.set))
    world, _ = make_world(cfg)
    algo = build_algorithm(cfg.algo, world, cfg.agent, 0)
    networks = learner_networks(algo)
    batch = args.batch
    settings = ", ".join([f"{args.preset} configuration", *args.set])
    print(f"{args.algo} on {args.env} ({settings}), {machine()}, one torch thread")
    for n_in, hidden, n_out, members in networks:
        print(f"  network {n_in} -> {hidden} -> {n_out}, {members} member(s), minibatch {batch}")
    print("| seeds | separate ms / step of all | stacked ms / step of all | gain | largest gradient gap |")
    print("|---|---|---|---|---|")
    gains = {}
    for seeds in args.seeds:
        steppers = [Stepper(*shape, seeds=seeds, batch=batch) for shape in networks]
        gap = max(s.gradient_gap() for s in steppers)
        separate = 1 / median_rate(lambda group=steppers: [s.step_separate() for s in group], 1, args.seconds)
        stacked = 1 / median_rate(lambda group=steppers: [s.step_stacked() for s in group], 1, args.seconds)
        gains[seeds] = separate / stacked
        print(f"| {seeds} | {separate * 1e3:.2f} | {stacked * 1e3:.2f} | {gains[seeds]:.2f}x | {gap:.1e} |")
    if 3 in gains:
        print(f"ensemble gain at 3 seeds: {gains[3]:.2f}")


if __name__ == "__main__":
    main()
