"""How fast the network fits a single training batch: a check of the output scaling and the loss.

    python -m benchmarks.overfit_one_batch [DATASET] [--steps 150]

Fits one batch of 8 crops from DATASET (default /tmp/sssbathy-train/data, from
benchmarks/make_training_data.sh) twice on one CPU thread: with the shipped output scaling
(heads in units of 1 % of the slant range) and with raw outputs in slant-range units and the
scale initialised at 0.01 (the first design). Prints the batch's MAE (m) every 25 steps.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from sssbathy.nn.model import Architecture, DepthFCN, laplace_nll
from sssbathy.nn.train import WindowSet


def fit(x: torch.Tensor, y: torch.Tensor, m: torch.Tensor, r: torch.Tensor, unit: float, steps: int) -> list[float]:
    torch.manual_seed(0)
    model = DepthFCN(Architecture(width=8, blocks=7, output_unit=unit))
    if unit == 1.0:
        with torch.no_grad():
            model.head.bias[1] = -4.6  # softplus(-4.6) = 0.01: the first design's initial scale
    optimiser = torch.optim.AdamW(model.parameters(), lr=1e-3)
    valid = m.bool()
    maes = []
    for step in range(steps + 1):
        mean, scale = model.depth(x)
        if step % 25 == 0:
            maes.append(float((torch.abs(mean.detach() - y) * r)[valid].mean()))
        loss = laplace_nll(mean, scale, y, m, beta=1.0)
        optimiser.zero_grad()
        loss.backward()
        optimiser.step()
    return maes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dataset", nargs="?", type=Path, default=Path("/tmp/sssbathy-train/data"))
    parser.add_argument("--steps", type=int, default=150)
    args = parser.parse_args()
    torch.set_num_threads(1)
    windows = WindowSet(args.dataset, "train")
    idx = np.random.default_rng(0).integers(0, len(windows), 8)
    x, y, m = windows.batch(idx, 128, np.random.default_rng(1), False)
    r = torch.from_numpy(windows.range_m[idx]).view(-1, 1, 1, 1)
    for label, unit in (("heads in 1 % of the range (shipped)", 0.01), ("raw outputs (first design)", 1.0)):
        maes = fit(x, y, m, r, unit, args.steps)
        print(f"{label:<38} MAE every 25 steps: " + " ".join(f"{v:.3f}" for v in maes))


if __name__ == "__main__":
    main()
