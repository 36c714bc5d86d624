"""Hand-written forward and backward passes of the learners' MLPs, into buffers kept across steps.

A gradient step of these small networks (batch 256, widths 128) spent as much time in autograd's
bookkeeping, fresh allocations and the optimiser's Python as in its matrix products
(benchmarks/train_speed.py profiles it). Here every layer is one batched product each way, written
into buffers allocated once per batch size, and the optimiser is AdamW's fused kernel called
directly. The maths is autograd's: tests/test_kernels.py compares every gradient with it.

All layers are seen as 3-D: ``k`` stacked networks of one shape (k = 1 for an ``nn.Sequential``,
2 for the twin critics), weights as ``(k, in, out)`` views, so one code path serves both.
"""

from __future__ import annotations

import torch
from torch import nn

Layer = tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]  # weight, bias, their gradients


def with_gradients(params) -> None:
    """Gradient tensors that stay: the kernels write into views of them."""
    for p in params:
        if p.grad is None:
            p.grad = torch.zeros_like(p)


def _linear_layers(net: nn.Sequential) -> list[Layer]:
    """``(k=1, in, out)`` views of an ``nn.Sequential`` of Linear and ReLU, and of its gradients."""
    with_gradients(net.parameters())
    layers = []
    for m in net:
        if isinstance(m, nn.Linear):
            layers.append(
                (
                    m.weight.t().unsqueeze(0),
                    m.bias.view(1, 1, -1),
                    m.weight.grad.t().unsqueeze(0),
                    m.bias.grad.view(1, 1, -1),
                )
            )
        elif not isinstance(m, nn.ReLU):
            raise TypeError(f"a kernel runs Linear and ReLU layers only, not {type(m).__name__}")
    return layers


def _ensemble_layers(weights: nn.ParameterList, biases: nn.ParameterList) -> list[Layer]:
    with_gradients((*weights, *biases))
    return [(w, b, w.grad, b.grad) for w, b in zip(weights, biases)]


class MLPKernel:
    """Forward and backward of ``k`` MLPs of one shape (ReLU between layers, none after the last).

    ``forward`` keeps every layer's input; ``backward`` may then run on the *first* rows of that
    forward only, so a caller can push two batches through one product and learn from one of them
    (the DDQN's s and s'). Gradients are written (not added) into the parameters' ``.grad``.

    Args:
        layers: Per layer ``(weight (k, in, out), bias (k, 1, out), weight grad, bias grad)``, views
            of the parameters themselves, so a kernel always runs the current weights.
    """

    def __init__(self, layers: list[Layer]):
        self.layers = layers
        self.k = layers[0][0].shape[0]
        self.widths = [layers[0][0].shape[1]] + [w.shape[2] for w, *_ in layers]
        self._buffers: dict[int, tuple[list[torch.Tensor], list[torch.Tensor]]] = {}
        self._acts: list[torch.Tensor] = []

    @classmethod
    def of(cls, net: nn.Module) -> MLPKernel:
        """The kernel of an ``nn.Linear``, an ``nn.Sequential`` MLP or an ``EnsembleMLP``."""
        if isinstance(net, nn.Linear):
            net = nn.Sequential(net)
        if isinstance(net, nn.Sequential):
            return cls(_linear_layers(net))
        return cls(_ensemble_layers(net.weights, net.biases))

    def _single_output(self, w: torch.Tensor) -> bool:
        """Whether a layer is stacked networks' one-unit head (the twin critics'): its parts run
        2.0-4.7x slower as batched products with one output column than member by member as
        matrix-vector products (``benchmarks/kernel_heads.py``)."""
        return self.k > 1 and w.shape[2] == 1

    def _scratch(self, rows: int):
        if rows not in self._buffers:
            like = self.layers[0][0]
            outs = [torch.empty(self.k, rows, w, dtype=like.dtype, device=like.device) for w in self.widths[1:]]
            grads = [torch.empty(self.k, rows, w, dtype=like.dtype, device=like.device) for w in self.widths[:-1]]
            self._buffers[rows] = outs, grads
        return self._buffers[rows]

    @torch.no_grad()
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """(k, rows, n_out) outputs of ``x`` (rows, n_in), shared by all k, or (k, rows, n_in)."""
        h = x.unsqueeze(0).expand(self.k, -1, -1) if x.dim() == 2 else x
        outs, _ = self._scratch(h.shape[1])
        self._acts = [h]
        last = len(self.layers) - 1
        for i, (w, b, _, _) in enumerate(self.layers):
            if self._single_output(w):
                for j in range(self.k):
                    torch.addmv(b[j, 0], h[j], w[j, :, 0], out=outs[i][j, :, 0])
            else:
                torch.baddbmm(b, h, w, out=outs[i])
            h = outs[i]
            if i < last:
                h.relu_()
                self._acts.append(h)
        return h

    @torch.no_grad()
    def backward(self, d_out: torch.Tensor, weight_grads: bool = True, input_grad: bool = False):
        """Back-propagate ``d_out`` (k, rows, n_out), the loss's gradient at the outputs of the first
        ``rows`` rows of the last forward. Writes the weight gradients if ``weight_grads``; returns
        the gradient at the input, summed over the k networks, if ``input_grad``."""
        rows = d_out.shape[1]
        _, grads = self._scratch(rows)
        d = d_out
        for i in range(len(self.layers) - 1, -1, -1):
            w, _, w_grad, b_grad = self.layers[i]
            h = self._acts[i][:, :rows]
            single = self._single_output(w)
            if weight_grads:
                if single:
                    for j in range(self.k):
                        torch.mv(h[j].t(), d[j, :, 0], out=w_grad[j, :, 0])
                else:
                    torch.bmm(h.transpose(1, 2), d, out=w_grad)
                torch.sum(d, 1, keepdim=True, out=b_grad)
            if i == 0 and not input_grad:
                return None
            if single:  # an outer product: no sums, so exactly the batched product's values
                torch.mul(d, w.transpose(1, 2), out=grads[i])
            else:
                torch.bmm(d, w.transpose(1, 2), out=grads[i])
            d = grads[i]
            if i > 0:
                torch.ops.aten.threshold_backward.grad_input(d, h, 0.0, grad_input=d)
        return d.sum(0)


def adamw_step(optimizer: torch.optim.AdamW) -> None:
    """One step of a fused ``torch.optim.AdamW``, calling its kernel directly.

    ``optimizer.step()`` spends about a millisecond of Python per call on these small networks, as
    long as the kernel itself. Same state, same update; the first step (which creates the state)
    and any optimiser unlike ours go through ``step()``.
    """
    group = optimizer.param_groups[0]
    params = group["params"]
    state = optimizer.state
    if len(optimizer.param_groups) > 1 or not group["fused"] or group["amsgrad"] or params[0] not in state:
        optimizer.step()
        return
    steps = [state[p]["step"] for p in params]
    torch._foreach_add_(steps, 1)
    beta1, beta2 = group["betas"]
    torch._fused_adamw_(
        params,
        [p.grad for p in params],
        [state[p]["exp_avg"] for p in params],
        [state[p]["exp_avg_sq"] for p in params],
        [],
        steps,
        lr=group["lr"],
        beta1=beta1,
        beta2=beta2,
        weight_decay=group["weight_decay"],
        eps=group["eps"],
        amsgrad=False,
        maximize=group["maximize"],
    )
