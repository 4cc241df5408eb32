"""Tiled, batched, deterministic inference over whole lines, and ensembles as mixtures.

A side of a line (pings x bins) of any length is cut into windows of ``window`` pings with
``overlap``; each window's outputs are blended back with a triangular weight along track (so
seams vanish), and lines shorter than a window are padded by reflection. An ensemble is
combined as a mixture (Lakshminarayanan et al. 2017): the mean of the members' means, and the
variance of the mixture, i.e. the mean of the members' variances plus the spread of their means.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch

from sssbathy.nn.model import DepthFCN

LAPLACE_STD = float(np.sqrt(2.0))  # standard deviation of a Laplace distribution per unit scale


def window_starts(pings: int, window: int, step: int) -> list[int]:
    """Starts of the windows covering ``pings`` (the last one aligned with the end)."""
    if pings <= window:
        return [0]
    starts = list(range(0, pings - window + 1, step))
    if starts[-1] != pings - window:
        starts.append(pings - window)
    return starts


def predict_side(models: list[DepthFCN], inputs: np.ndarray, window: int = 256, overlap: float = 0.5,
                 batch: int = 8, on_pings: Callable[[int], None] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Mixture mean and standard deviation ``(pings, bins)`` (network units) for inputs ``(C, pings, bins)``.

    ``on_pings``, when given, is called after each batch of windows with the number of pings it
    finished (they add up to ``pings``), for progress.
    """
    channels, pings, bins = inputs.shape
    pad = max(0, window - pings)
    data = np.pad(inputs, ((0, 0), (0, pad), (0, 0)), mode="reflect") if pad else inputs
    total = data.shape[1]
    step = max(1, int(window * (1 - overlap)))
    starts = window_starts(total, window, step)
    taper = np.minimum(np.arange(window) + 1, np.arange(window)[::-1] + 1).astype(np.float64)
    taper = (taper / taper.max())[:, None]
    weight = np.zeros((total, 1))
    mean_sum = np.zeros((len(models), total, bins))
    second_sum = np.zeros((len(models), total, bins))
    reported = 0
    with torch.inference_mode():
        for b in range(0, len(starts), batch):
            chunk = starts[b : b + batch]
            x = torch.from_numpy(np.stack([data[:, s : s + window] for s in chunk]).astype(np.float32))
            for m, model in enumerate(models):
                mean, scale = model.depth(x)
                mean = mean[:, 0].double().numpy()
                var = (LAPLACE_STD * scale[:, 0].double().numpy()) ** 2
                for j, s in enumerate(chunk):
                    mean_sum[m, s : s + window] += taper * mean[j]
                    second_sum[m, s : s + window] += taper * (var[j] + mean[j] ** 2)
            for s in chunk:
                weight[s : s + window] += taper
            if on_pings is not None:
                # Windows run in order: pings before the next batch's first window are finished.
                finished = min(pings, starts[b + batch]) if b + batch < len(starts) else pings
                on_pings(finished - reported)
                reported = finished
    mean_m = mean_sum / weight[None]
    second_m = second_sum / weight[None]
    mixture_mean = mean_m.mean(axis=0)
    mixture_var = np.maximum(second_m.mean(axis=0) - mixture_mean**2, 1e-12)
    return mixture_mean[:pings].astype(np.float32), np.sqrt(mixture_var[:pings]).astype(np.float32)
