"""A linear layer whose weight is stored inputs-first, ``(in_features, out_features)``.

``torch.nn.Linear`` stores ``(out, in)`` and computes ``x @ W.T``. Batched over per-agent
parameters with ``torch.vmap`` (:class:`~torchrl.modules.MultiAgentNetBase`), the gradient of
``W`` comes out as ``(agents, in, out)`` and is copied, transposed, into the parameter's layout
on every backward pass; for the per-agent MLPs of the formation env that copy took a third of
an optimizer step. Stored ``(in, out)``, the forward pass is ``x @ W`` and the gradient
``x.T @ g`` already has the parameter's layout, so no copy is made.
"""

from __future__ import annotations

import math

import torch
from torch import nn


class Linear(nn.Module):
    """``y = x @ kernel + bias`` with ``kernel`` of shape ``(in_features, out_features)``.

    Initialised as :class:`torch.nn.Linear` (the same draws from the same generator, so a seed
    gives the same initial function), and loads a ``torch.nn.Linear`` state dict (its
    ``weight`` transposed into ``kernel``). Input ``(*, in_features)``, output
    ``(*, out_features)``.
    """

    def __init__(self, in_features: int, out_features: int, *, bias: bool = True) -> None:
        super().__init__()
        self.in_features = in_features
        self.out_features = out_features
        weight = torch.empty(out_features, in_features)
        nn.init.kaiming_uniform_(weight, a=math.sqrt(5))
        self.kernel = nn.Parameter(weight.t().contiguous())
        if bias:
            bound = 1 / math.sqrt(in_features) if in_features > 0 else 0
            self.bias = nn.Parameter(torch.empty(out_features).uniform_(-bound, bound))
        else:
            self.register_parameter("bias", None)
        self._register_load_state_dict_pre_hook(_from_torch_linear)

    def forward(self, inputs: torch.Tensor) -> torch.Tensor:
        outputs = inputs @ self.kernel
        return outputs if self.bias is None else outputs + self.bias

    def extra_repr(self) -> str:
        return f"in_features={self.in_features}, out_features={self.out_features}"


def _from_torch_linear(state_dict: dict, prefix: str, *args) -> None:
    """A ``torch.nn.Linear`` state dict's ``weight (out, in)`` as this layer's ``kernel``."""
    weight = state_dict.pop(prefix + "weight", None)
    if weight is not None and prefix + "kernel" not in state_dict:
        state_dict[prefix + "kernel"] = weight.transpose(-1, -2)
