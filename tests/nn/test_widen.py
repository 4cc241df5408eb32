"""Widening a network keeps what it computes, and the copies can then learn apart."""

from __future__ import annotations

import pytest
import torch

from sssbathy.nn.inputs import IN_CHANNELS
from sssbathy.nn.model import Architecture, DepthFCN, laplace_nll
from sssbathy.nn.widen import widen


def _trained_looking(arch: Architecture) -> DepthFCN:
    # A fresh network's mean head is zero; randomise every weight so the test compares non-trivial outputs.
    torch.manual_seed(3)
    model = DepthFCN(arch)
    with torch.no_grad():
        for parameter in model.parameters():
            parameter.add_(0.3 * torch.randn_like(parameter))
    return model.eval()


@pytest.mark.parametrize("narrow, wide", [(4, 8), (4, 6), (4, 4)])
def test_the_wider_network_gives_the_same_output(narrow: int, wide: int) -> None:
    model = _trained_looking(Architecture(width=narrow, blocks=2))
    wider = widen(model, wide, seed=1).eval()
    assert wider.arch.width == wide and wider.arch.blocks == 2
    x = torch.randn(2, IN_CHANNELS, 32, 64)
    with torch.no_grad():
        (mean, scale), (wide_mean, wide_scale) = model(x), wider(x)
    assert mean.abs().mean() > 1e-3  # the comparison is not between zeros
    torch.testing.assert_close(wide_mean, mean, rtol=1e-4, atol=1e-6)
    torch.testing.assert_close(wide_scale, scale, rtol=1e-4, atol=1e-6)


def test_copied_channels_get_different_gradients() -> None:
    model = _trained_looking(Architecture(width=4, blocks=1))
    wider = widen(model, 8, seed=0).train()
    x, target = torch.randn(2, IN_CHANNELS, 32, 64), 0.01 * torch.randn(2, 1, 32, 64)
    mean, scale = wider(x)
    laplace_nll(mean, scale, target, torch.ones_like(target)).backward()
    weight, grad = wider.down[0][0].weight, wider.down[0][0].weight.grad
    copies = [(i, j) for i in range(8) for j in range(i) if torch.equal(weight[i], weight[j])]
    assert len(copies) >= 4  # the four extra channels each copy one of the first four
    for i, j in copies:
        assert not torch.allclose(grad[i], grad[j]), f"channel {i} would stay a copy of channel {j}"

def test_narrowing_is_refused() -> None:
    with pytest.raises(ValueError, match="cannot widen a width-8 network to width 4"):
        widen(DepthFCN(Architecture(width=8, blocks=1)), 4)
