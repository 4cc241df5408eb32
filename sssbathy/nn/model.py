"""The fully convolutional depth network with a Laplacian uncertainty head (Xie, Bore, Folkesson).

Architecture (as in the paper, widths and depth are options):

- three conv-InstanceNorm-ReLU modules: a 7x7 convolution at full resolution, then two 3x3
  convolutions of stride 2 (so the feature maps are a quarter of the window on each side);
- ``blocks`` residual blocks (two 3x3 conv-InstanceNorm layers with a skip connection);
- two transposed convolutions (stride 2) back to full resolution;
- a final 7x7 convolution to two outputs per pixel: the depth mean and a raw scale, made
  positive by ``softplus(.) + 1e-6``.

The outputs are in units of the ping's slant range (see :mod:`sssbathy.nn.inputs`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch import nn
from torch.nn import functional as F

from sssbathy.nn.inputs import IN_CHANNELS, PRIOR_CHANNEL

EPS = 1e-6


@dataclass(frozen=True)
class Architecture:
    """Size of the network; stored in every checkpoint so that it is rebuilt exactly."""

    in_channels: int = IN_CHANNELS
    width: int = 16
    blocks: int = 7
    # Both heads work in units of this share of the slant range (0.5 m at 50 m): depths vary by
    # about 1 % of the range within a window, so raw outputs of order 1 are the right size for
    # the optimiser, and the scale starts where softplus still has a gradient.
    output_unit: float = 0.01

    def to_dict(self) -> dict:
        return asdict(self)


class InstanceNorm(nn.InstanceNorm2d):
    """Instance normalisation with affine weights, computed as a group norm of one channel per group.

    The same statistics (mean and biased variance over each sample's channel) and the same
    parameters as ``nn.InstanceNorm2d(affine=True)``, whose checkpoints it loads; torch's CPU group
    norm kernel is four to six times faster than its instance norm on the network's feature maps
    (docs/network.md, "Inference").
    """

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.group_norm(x, self.num_features, self.weight, self.bias, self.eps)


def _conv_norm_relu(cin: int, cout: int, kernel: int, stride: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Conv2d(cin, cout, kernel, stride=stride, padding=kernel // 2, padding_mode="reflect" if stride == 1 else "zeros"),
        InstanceNorm(cout, affine=True),
        nn.ReLU(inplace=True),
    )


def wide_conv(conv: nn.Conv2d, x: torch.Tensor) -> torch.Tensor:
    """``conv(x)`` computed in channels-last layout, returned in the usual (contiguous) layout.

    For the network's two 7x7 convolutions at full resolution, with few channels in or out
    (5 -> width, width -> 2), oneDNN's channels-last kernels on the CPU take half the time of its
    NCHW ones (docs/network.md, "Inference"); the smaller convolutions gain less than the layout
    changes cost. Same weights, same sums in another order: float32 rounding.
    """
    x = x.contiguous(memory_format=torch.channels_last)  # before padding: the pad keeps the layout
    if conv.padding_mode != "zeros":
        pad = [p for p in reversed(conv.padding) for _ in range(2)]  # type: ignore[union-attr]
        x, padding = F.pad(x, pad, mode=conv.padding_mode), 0
    else:
        padding = conv.padding  # type: ignore[assignment]
    out = F.conv2d(x, conv.weight.contiguous(memory_format=torch.channels_last),
                   conv.bias, conv.stride, padding, conv.dilation, conv.groups)
    return out.contiguous()


class ResidualBlock(nn.Module):
    """Two 3x3 conv-InstanceNorm layers with a skip connection."""

    def __init__(self, channels: int) -> None:
        super().__init__()
        self.body = nn.Sequential(
            nn.Conv2d(channels, channels, 3, padding=1, padding_mode="reflect"),
            InstanceNorm(channels, affine=True),
            nn.ReLU(inplace=True),
            nn.Conv2d(channels, channels, 3, padding=1, padding_mode="reflect"),
            InstanceNorm(channels, affine=True),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x + self.body(x)


class DepthFCN(nn.Module):
    """Input ``(N, in_channels, H, W)`` with H, W multiples of 4; output mean and scale ``(N, 1, H, W)`` each."""

    def __init__(self, arch: Architecture) -> None:
        super().__init__()
        w = arch.width
        self.arch = arch
        self.down = nn.Sequential(
            _conv_norm_relu(arch.in_channels, w, 7, 1),
            _conv_norm_relu(w, 2 * w, 3, 2),
            _conv_norm_relu(2 * w, 4 * w, 3, 2),
        )
        self.blocks = nn.Sequential(*[ResidualBlock(4 * w) for _ in range(arch.blocks)])
        self.up = nn.Sequential(
            nn.ConvTranspose2d(4 * w, 2 * w, 3, stride=2, padding=1, output_padding=1),
            InstanceNorm(2 * w, affine=True),
            nn.ReLU(inplace=True),
            nn.ConvTranspose2d(2 * w, w, 3, stride=2, padding=1, output_padding=1),
            InstanceNorm(w, affine=True),
            nn.ReLU(inplace=True),
        )
        self.head = nn.Conv2d(w, 2, 7, padding=3, padding_mode="reflect")
        # The mean is a correction to a prior (sssbathy.nn.inputs): start it at exactly zero, and
        # the scale at one output unit (1 % of the range), so training starts from the prior.
        with torch.no_grad():
            self.head.weight[0].zero_()
            self.head.bias[0] = 0.0
            self.head.bias[1] = 0.5413  # softplus(0.5413) = 1

    def depth(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """What the network predicts: seabed depth below the sonar (the input's sparse prior plus the
        network's correction) and its Laplace scale, both in units of the slant range (sssbathy.nn.inputs)."""
        correction, scale = self(x)
        return x[:, PRIOR_CHANNEL : PRIOR_CHANNEL + 1] + correction, scale

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Mean (the correction to the prior) and Laplace scale, both in units of the slant range."""
        first, *rest = self.down[0]
        x = first(x) if x.is_cuda else wide_conv(first, x)
        for module in rest:
            x = module(x)
        x = self.up(self.blocks(self.down[1:](x)))
        out = self.head(x) if x.is_cuda else wide_conv(self.head, x)
        unit = self.arch.output_unit
        mean = out[:, :1] * unit
        scale = (F.softplus(out[:, 1:]) + EPS) * unit
        return mean, scale


def laplace_nll(mean: torch.Tensor, scale: torch.Tensor, target: torch.Tensor, mask: torch.Tensor, beta: float = 0.0) -> torch.Tensor:
    """The paper's loss, ``|d - mu| / s + log s`` averaged over valid pixels (``s`` the Laplace scale).

    This is the negative log-likelihood of a Laplace distribution with scale ``s`` up to the
    constant ``log 2``; the paper calls ``s`` the variance ``sigma^2``.

    ``beta > 0`` weights each pixel's term by ``s**beta`` held constant (the beta-NLL of Seitzer et
    al., ICLR 2022). The plain NLL's gradient on the mean is ``sign(d - mu) / s``, so pixels the
    network is unsure of (far from any sounding, exactly where the sidescan has to do the work)
    teach the mean least; with ``beta = 1`` every pixel pulls the mean equally, as an L1 loss
    would, while the scale still converges to the same optimum (``s = |d - mu|`` in expectation).
    ``beta = 0`` is the paper's loss.
    """
    valid = mask.bool()
    if not valid.any():
        return mean.sum() * 0.0
    loss = torch.abs(target - mean) / scale + torch.log(scale)
    if beta:
        loss = loss * scale.detach() ** beta
    return loss[valid].mean()
