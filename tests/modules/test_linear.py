"""The inputs-first linear layer: nn.Linear's function and initialisation, its state dicts."""

from __future__ import annotations

import torch
from phalanx.modules.linear import Linear
from torch import nn


def test_same_seed_same_initial_function_as_torch_linear():
    torch.manual_seed(3)
    reference = nn.Linear(7, 5)
    torch.manual_seed(3)
    layer = Linear(7, 5)
    inputs = torch.randn(2, 4, 7)
    torch.testing.assert_close(layer(inputs), reference(inputs))
    assert layer.kernel.shape == (7, 5) and layer.kernel.is_contiguous()


def test_loads_a_torch_linear_state_dict_and_keeps_its_own():
    reference, layer = nn.Linear(6, 6), Linear(6, 6)  # square: the shape cannot tell them apart
    layer.load_state_dict(reference.state_dict())
    inputs = torch.randn(3, 6)
    torch.testing.assert_close(layer(inputs), reference(inputs))
    copy = Linear(6, 6)
    copy.load_state_dict(layer.state_dict())
    torch.testing.assert_close(copy(inputs), layer(inputs))


def test_no_bias():
    layer = Linear(4, 2, bias=False)
    assert layer.bias is None and torch.equal(layer(torch.zeros(1, 4)), torch.zeros(1, 2))
