"""Population-batched networks: every parameter has a leading member dimension ``S``.

One ``torch.baddbmm`` per layer evaluates all members at once; member ``s`` is initialised from
its own ``torch.Generator`` (:func:`algorithms.seeding.torch_generators`), so its weights do not
depend on which population it is part of.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import torch
from torch import nn


class PopulationLinear(nn.Module):
    """``y[s] = x[s] @ W[s] + b[s]`` for every member ``s``; ``x`` float32 [S, N, in].

    Initialised like ``torch.nn.Linear`` (uniform in +-1/sqrt(fan_in)), member by member.
    """

    def __init__(
        self,
        in_features: int,
        out_features: int,
        generators: Sequence[torch.Generator],
        bias: bool = True,
        fan_in: int | None = None,
    ) -> None:
        super().__init__()
        s = len(generators)
        bound = 1.0 / math.sqrt(fan_in or in_features)
        weight = torch.empty(s, in_features, out_features)
        bias_t = torch.empty(s, 1, out_features) if bias else None
        for i, g in enumerate(generators):
            weight[i].uniform_(-bound, bound, generator=g)
            if bias_t is not None:
                bias_t[i].uniform_(-bound, bound, generator=g)
        self.weight = nn.Parameter(weight)
        self.bias = nn.Parameter(bias_t) if bias_t is not None else None

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.bias is None:
            return torch.bmm(x, self.weight)
        return torch.baddbmm(self.bias, x, self.weight)


class PopulationMLP(nn.Module):
    """An MLP with ReLU hidden layers for all members at once.

    The first layer takes several inputs (e.g. state and action parameters) through separate
    weight blocks summed together, so no input concatenation is needed in the hot path.
    """

    def __init__(
        self,
        input_sizes: Sequence[int],
        hidden: Sequence[int],
        output_size: int,
        generators: Sequence[torch.Generator],
        output_scale: float | None = None,
    ) -> None:
        super().__init__()
        h0 = hidden[0] if hidden else output_size
        fan_in = sum(input_sizes)  # initialised as one layer over the concatenated inputs
        self.inputs = nn.ModuleList(
            PopulationLinear(n, h0, generators, bias=(j == 0), fan_in=fan_in)
            for j, n in enumerate(input_sizes)
        )
        sizes = [h0, *hidden[1:], output_size] if hidden else []
        self.layers = nn.ModuleList(
            PopulationLinear(a, b, generators) for a, b in itertools.pairwise(sizes)
        )
        if output_scale is not None:
            with torch.no_grad():
                last = self.layers[-1] if self.layers else self.inputs[0]
                last.weight.mul_(output_scale)
                last.bias.mul_(output_scale)

    def forward(self, *inputs: torch.Tensor) -> torch.Tensor:
        h = self.inputs[0](inputs[0])
        for layer, x in zip(list(self.inputs)[1:], inputs[1:], strict=True):
            h = torch.baddbmm(h, x, layer.weight)
        for layer in self.layers:
            h = layer(torch.relu_(h))
        return h
