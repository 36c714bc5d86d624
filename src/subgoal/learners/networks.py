"""Networks and input encodings shared by the learners.

Inputs are pose and goal *ids*; an ``Encoder`` turns them into float features
by gathering rows of precomputed tables, so no per-sample Python runs when a
batch is encoded.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import torch
from torch import nn

from subgoal.worlds.core import N_DIRS, World
from subgoal.worlds.limits import memory_limit

EncodingName = Literal["raw", "onehot", "grid"]
ENCODINGS: tuple[str, ...] = ("raw", "onehot", "grid")


def validate_learner(cfg, prefix: str) -> None:
    """Checks shared by the learner configs: widths, encoding, optimiser, discount, replay."""
    if not cfg.hidden or any(int(h) <= 0 for h in cfg.hidden):
        raise ValueError(f"{prefix}hidden must be positive widths, got {cfg.hidden}")
    check_widths_fit(tuple(int(h) for h in cfg.hidden), f"{prefix}hidden")
    if cfg.encoding not in ENCODINGS:
        raise ValueError(f"{prefix}encoding must be one of {', '.join(ENCODINGS)}, got {cfg.encoding!r}")
    for name in ("lr", "buffer_size", "batch_size"):
        if getattr(cfg, name) <= 0:
            raise ValueError(f"{prefix}{name} must be positive, got {getattr(cfg, name)}")
    if not 0.0 <= cfg.gamma <= 1.0:
        raise ValueError(f"{prefix}gamma must lie in [0, 1], got {cfg.gamma}")
    if not 0.0 < cfg.tau <= 1.0:
        raise ValueError(f"{prefix}tau must lie in (0, 1], got {cfg.tau}")
    if cfg.updates_per_episode < 0:
        raise ValueError(f"{prefix}updates_per_episode must be >= 0, got {cfg.updates_per_episode}")
    check_device(cfg.device, f"{prefix}device")


# float32 copies of a learner's weights: the networks and their targets, twin critics, gradients and
# Adam's two moments.
WEIGHT_COPIES = 8


def check_widths_fit(hidden: tuple[int, ...], what: str) -> None:
    """Refuse hidden widths whose weights alone would not fit in memory, before torch allocates them."""
    weights = sum(a * b for a, b in zip(hidden, hidden[1:])) + sum(hidden)
    need = weights * 4 * WEIGHT_COPIES
    limit = memory_limit()
    if need > limit:
        raise ValueError(
            f"{what}={list(hidden)}: {weights:,} weights a network would need about {need / 2**30:,.1f} GB "
            f"with its copies, more than the limit of {limit / 2**30:,.1f} GB"
        )


def check_device(name: str, what: str = "device") -> torch.device:
    """The torch device ``name`` names, if this machine has it."""
    try:
        device = torch.device(name)
    except (RuntimeError, TypeError):
        raise ValueError(f"{what} must name a torch device (cpu, cuda, cuda:1, mps), got {name!r}") from None
    backend = getattr(torch, device.type, None)
    if device.type != "cpu" and not (backend is not None and backend.is_available()):
        raise ValueError(f"{what}: this machine has no {device.type} device (torch sees none)")
    return device


def mlp(n_in: int, hidden: tuple[int, ...], n_out: int) -> nn.Sequential:
    """Linear -> ReLU for every hidden layer, then a final Linear."""
    layers: list[nn.Module] = []
    for width in hidden:
        layers += [nn.Linear(n_in, width), nn.ReLU()]
        n_in = width
    layers.append(nn.Linear(n_in, n_out))
    return nn.Sequential(*layers)


def numpy_layers(module: nn.Module) -> list[tuple[np.ndarray, np.ndarray]]:
    """Copies of a module's ``nn.Linear`` layers, in order, as ``numpy_forward`` takes them:
    ``(weight transposed, bias)``."""
    return [
        (m.weight.detach().cpu().numpy().T.copy(), m.bias.detach().cpu().numpy().copy())
        for m in module.modules()
        if isinstance(m, nn.Linear)
    ]


def numpy_forward(layers: list[tuple[np.ndarray, np.ndarray]], x: np.ndarray) -> np.ndarray:
    """An MLP's forward pass on numpy copies of its ``(weight, bias)`` layers (ReLU between them):
    a handful of samples costs microseconds, where a torch call costs its fixed overhead."""
    *hidden, (w_out, b_out) = layers
    for w, b in hidden:
        x = np.maximum(x @ w + b, 0.0)
    return x @ w_out + b_out


class EnsembleMLP(nn.Module):
    """``k`` independent MLPs of one shape evaluated together with batched matrix products.

    Each member is initialised as ``nn.Linear`` would initialise it; the output has shape
    (k, batch, n_out). Twin critics run as one module: half the kernel launches, same maths.
    """

    def __init__(self, k: int, n_in: int, hidden: tuple[int, ...], n_out: int):
        super().__init__()
        widths = [n_in, *hidden, n_out]
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for fan_in, fan_out in zip(widths[:-1], widths[1:]):
            w = torch.empty(k, fan_in, fan_out)
            b = torch.empty(k, 1, fan_out)
            for i in range(k):
                layer = nn.Linear(fan_in, fan_out)
                w[i] = layer.weight.detach().T
                b[i, 0] = layer.bias.detach()
            self.weights.append(nn.Parameter(w))
            self.biases.append(nn.Parameter(b))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = x.unsqueeze(0).expand(len(self.weights[0]), -1, -1)
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases)):
            h = torch.baddbmm(b, h, w)
            if i < last:
                h = torch.relu(h)
        return h


def hat_features(u: np.ndarray, n: int) -> np.ndarray:
    """Each value of ``u`` (in [0, n), cell k spanning [k, k + 1)) as n piecewise-linear "hat"
    weights max(0, 1 - |u - (k + 1/2)|): one-hot at a cell's centre, shared between the two
    nearest cells elsewhere, so a continuous point keeps a gradient."""
    centres = np.arange(n, dtype=np.float32) + 0.5
    return np.maximum(0.0, 1.0 - np.abs(np.asarray(u, np.float32)[..., None] - centres)).astype(np.float32)


def pose_features(xyd: np.ndarray, world: World, encoding: EncodingName) -> np.ndarray:
    """Network inputs of (x, y[, direction]) rows, walls included, in ``encoding``."""
    if encoding == "raw":
        # The original fed the integers as floats, unscaled.
        return xyd.astype(np.float32)
    if encoding == "grid":
        # One weight per column, row and direction: neighbouring cells differ in two inputs by 1
        # whatever the world's size, where scaled coordinates differ by 1 / width.
        sizes = (world.layout.width, world.layout.height, N_DIRS)[: xyd.shape[1]]
        return np.concatenate([hat_features(xyd[:, k] + 0.5, n) for k, n in enumerate(sizes)], axis=1)
    # Coordinates scaled to [0, 1], direction one-hot: every input on the same scale.
    scale = np.array([max(world.layout.width - 1, 1), max(world.layout.height - 1, 1)], dtype=np.float32)
    xy = xyd[:, :2].astype(np.float32) / scale
    if xyd.shape[1] == 2:
        return xy
    onehot = np.eye(N_DIRS, dtype=np.float32)[xyd[:, 2]]
    return np.concatenate([xy, onehot], axis=1)


class Encoder:
    """Feature tables for poses and goals of one world.

    ``pose_table[p]`` and ``goal_table[g]`` are the features of pose id ``p``
    and goal id ``g``; ``states(ids)`` / ``goals(ids)`` gather a batch on ``device``.
    """

    def __init__(self, world: World, encoding: EncodingName, device: str | torch.device = "cpu"):
        if encoding not in ENCODINGS:
            raise ValueError(f"unknown encoding {encoding!r}; choose one of {', '.join(ENCODINGS)}")
        self.encoding = encoding
        self.device = torch.device(device)
        self.pose_np = pose_features(world.pose_xyd, world, encoding)
        self.goal_np = pose_features(world.goal_xy(np.arange(world.n_goals)), world, encoding)
        self.pose_table = torch.from_numpy(self.pose_np).to(self.device)
        self.goal_table = torch.from_numpy(self.goal_np).to(self.device)
        self.pose_dim = self.pose_table.shape[1]
        self.goal_dim = self.goal_table.shape[1]

    def states(self, ids) -> torch.Tensor:
        return self.pose_table[_index(ids, self.device)]

    def goals(self, ids) -> torch.Tensor:
        return self.goal_table[_index(ids, self.device)]

    def inputs(self, states, goals) -> torch.Tensor:
        """A network's input: the features of each state beside those of its goal."""
        return torch.cat([self.states(states), self.goals(goals)], dim=1)


def _index(ids, device: torch.device) -> torch.Tensor:
    if isinstance(ids, torch.Tensor):
        return ids.to(device)
    return on_device(np.ascontiguousarray(ids, dtype=np.int64), device)


def on_device(array: np.ndarray, device: torch.device) -> torch.Tensor:
    """A numpy batch column as a tensor on ``device`` (shared memory on the CPU)."""
    return torch.from_numpy(array).to(device)
