"""Widening a trained network without changing what it computes (Net2WiderNet, Chen et al., ICLR 2016).

The shipped members were trained on a 2-core CPU at width 8 and fit their training windows no
better than their test windows (MAE 0.315 against 0.329 m): they are short of capacity, not of
data. Training a wider network from scratch would throw away hundreds of CPU minutes, so a
wider one is started from the narrow one instead:

- every channel of the wider network copies one channel of the narrow one (the first ``n`` copy
  themselves, the extra ones copy channels drawn at random);
- a layer that *reads* a copied channel splits the narrow layer's weight for it among the
  copies, in random shares that sum to one.

Copies of a channel carry identical values (convolution, InstanceNorm and ReLU act per channel),
so the sum a reading layer forms is unchanged and the wider network gives the same output as the
narrow one (to float rounding). The unequal shares give the copies different gradients, so they
drift apart in training and the new capacity gets used. The residual stream uses one channel map
throughout, so the skip connections stay consistent.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import torch

from sssbathy.nn.model import DepthFCN


class _ChannelMap:
    """Which narrow channel each wide channel copies, and the share of a reading weight each copy gets."""

    def __init__(self, narrow: int, wide: int, rng: np.random.Generator) -> None:
        self.source = np.concatenate([np.arange(narrow), rng.integers(0, narrow, wide - narrow)])
        # Shares of 1/copies, jittered by +-20 % and renormalised per source channel.
        raw = rng.uniform(0.8, 1.2, wide)
        totals = np.bincount(self.source, weights=raw, minlength=narrow)
        self.share = torch.tensor(raw / totals[self.source], dtype=torch.float32)
        self.index = torch.as_tensor(self.source, dtype=torch.long)

    def produce(self, tensor: torch.Tensor, dim: int = 0) -> torch.Tensor:
        """``tensor`` with its output channels (along ``dim``) copied to the wide layout."""
        return tensor.index_select(dim, self.index)

    def read(self, tensor: torch.Tensor, dim: int = 1) -> torch.Tensor:
        """``tensor`` with its input channels (along ``dim``) split among the copies."""
        shape = [1] * tensor.dim()
        shape[dim] = -1
        return tensor.index_select(dim, self.index) * self.share.view(shape)


def widen(model: DepthFCN, width: int, seed: int = 0) -> DepthFCN:
    """A network of ``width`` (at least the model's) that computes what ``model`` computes.

    ValueError when ``width`` is smaller than the model's width.
    """
    arch = model.arch
    if width < arch.width:
        raise ValueError(f"cannot widen a width-{arch.width} network to width {width}")
    rng = np.random.default_rng(seed)
    maps = {k: _ChannelMap(k * arch.width, k * width, rng) for k in (1, 2, 4)}
    old = {k: v.detach().clone() for k, v in model.state_dict().items()}
    wide = DepthFCN(replace(arch, width=width))
    new: dict[str, torch.Tensor] = {}

    def conv(name: str, reads: int | None, makes: int | None, transposed: bool = False) -> None:
        # Conv2d weights are (out, in, k, k); ConvTranspose2d weights are (in, out, k, k).
        out_dim, in_dim = (1, 0) if transposed else (0, 1)
        weight, bias = old[f"{name}.weight"], old[f"{name}.bias"]
        if reads is not None:
            weight = maps[reads].read(weight, in_dim)
        if makes is not None:
            weight = maps[makes].produce(weight, out_dim)
            bias = maps[makes].produce(bias)
        new[f"{name}.weight"], new[f"{name}.bias"] = weight, bias

    def norm(name: str, makes: int) -> None:
        for part in ("weight", "bias"):
            new[f"{name}.{part}"] = maps[makes].produce(old[f"{name}.{part}"])

    conv("down.0.0", None, 1)
    norm("down.0.1", 1)
    conv("down.1.0", 1, 2)
    norm("down.1.1", 2)
    conv("down.2.0", 2, 4)
    norm("down.2.1", 4)
    for block in range(arch.blocks):
        for layer in (0, 3):
            conv(f"blocks.{block}.body.{layer}", 4, 4)
            norm(f"blocks.{block}.body.{layer + 1}", 4)
    conv("up.0", 4, 2, transposed=True)
    norm("up.1", 2)
    conv("up.3", 2, 1, transposed=True)
    norm("up.4", 1)
    conv("head", 1, None)
    wide.load_state_dict(new, strict=True)
    wide.train(model.training)
    return wide
