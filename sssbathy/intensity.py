"""Sonar-independent intensity: across-track downsampling and per-range-bin log-ratio normalisation.

Raw sidescan intensities depend on the sonar as much as on the seabed: gain, time-varying gain,
the vertical beam pattern, the source level and the sample type (8, 12, 16 bit) all change the
numbers. What carries the seabed slope is how a pixel compares with the *typical* return at the
same range. sssbathy therefore normalises each side of a line as

    I_n(k, i) = clip(log(I(k, i) / m_i), -3, 3),   m_i = median over pings k of I(k, i)

where ``m_i`` is the median (over the line's pings, zeros excluded) of range bin ``i``. Every
range-only factor (gain, TVG, beam pattern, spreading and absorption left over, bit depth) is a
multiplication per bin and cancels; what remains is the relative brightness of a pixel, which
is what the incidence angle on the local slope changes. The log makes speckle additive and
compresses saturated highlights.
"""

from __future__ import annotations

import warnings

import numpy as np

CLIP = 3.0


def downsample_bins(image: np.ndarray, bins: int) -> np.ndarray:
    """Average ``(pings, samples)`` into ``(pings, bins)`` across track (linear intensities)."""
    samples = image.shape[1]
    if samples == bins:
        return image.astype(np.float32)
    edges = np.floor(np.arange(bins + 1) * samples / bins).astype(np.int64)
    sums = np.add.reduceat(image.astype(np.float64), edges[:-1], axis=1)
    return (sums / np.diff(edges)[None, :]).astype(np.float32)


def downsample_mean_valid(values: np.ndarray, valid: np.ndarray, bins: int, min_share: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """Mean of the valid samples in each across-track block, and whether enough of it was valid."""
    samples = values.shape[1]
    edges = np.floor(np.arange(bins + 1) * samples / bins).astype(np.int64)
    width = np.diff(edges)[None, :]
    filled = np.where(valid, values, 0.0).astype(np.float64)
    sums = np.add.reduceat(filled, edges[:-1], axis=1)
    counts = np.add.reduceat(valid.astype(np.float64), edges[:-1], axis=1)
    mean = np.where(counts > 0, sums / np.maximum(counts, 1), 0.0)
    return mean.astype(np.float32), counts >= min_share * width


def normalize(image: np.ndarray) -> np.ndarray:
    """Per-range-bin log-ratio normalisation of one side of a line (see the module docs)."""
    data = image.astype(np.float32)
    masked = np.where(data > 0, data, np.nan)
    # A bin with no non-zero sample in any ping (the unrecorded near range of an XTF TimeDelay,
    # padding) has no median; it gets 1 below, and nanmedian's warning about it means nothing here.
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        median = np.nanmedian(masked, axis=0)
    median = np.where(np.isfinite(median) & (median > 0), median, 1.0)
    with np.errstate(divide="ignore"):
        ratio = np.log(np.maximum(data, 1e-3) / median[None, :])
    return np.clip(ratio, -CLIP, CLIP).astype(np.float32)


def centred_windows(values: np.ndarray, width: int) -> np.ndarray:
    """The ``2 * (width // 2) + 1`` samples centred on each sample along the last axis of
    ``values``, as float64, NaN beyond the ends: shape ``values.shape + (2 * (width // 2) + 1,)``
    (a read-only view of a padded copy). An even ``width`` takes one sample more, so that the
    window stays centred and there is one window per sample."""
    half = max(int(width), 1) // 2
    padding = [(0, 0)] * (values.ndim - 1) + [(half, half)]
    padded = np.pad(values.astype(np.float64), padding, mode="constant", constant_values=np.nan)
    return np.lib.stride_tricks.sliding_window_view(padded, 2 * half + 1, axis=-1)


def prefix_sums(values: np.ndarray) -> np.ndarray:
    """Cumulative sums along the last axis with a leading zero, as float64: ``out[..., j]`` is the
    sum of ``values[..., :j]``, so the sum over samples ``[a, b)`` is ``out[..., b] - out[..., a]``."""
    values = np.asarray(values)
    return np.concatenate([np.zeros(values.shape[:-1] + (1,)), np.cumsum(values, axis=-1)], axis=-1)


def running_statistic(values: np.ndarray, width: int, func) -> np.ndarray:
    """Centred running statistic of a 1-D series over ``width`` samples (an even width takes one
    more, :func:`centred_windows`): ``func`` is a nan-aware reduction taking ``axis``
    (``np.nanmedian``, ``np.nanmean``); NaN where a window holds no value.

    The series is padded with NaN, so at the ends the statistic uses only the samples that exist
    (edge padding would let one bad first sample fill half the window).
    """
    windows = centred_windows(values, width)
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN windows
        return func(windows, axis=1)


def true_runs(mask: np.ndarray) -> list[np.ndarray]:
    """Index arrays of the consecutive True runs of a 1-D ``mask``, in order."""
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return []
    breaks = np.flatnonzero(np.diff(idx) > 1) + 1
    return np.split(idx, breaks)


def running_mean(image: np.ndarray, width: int, axis: int) -> np.ndarray:
    """Centred running mean of ``width`` samples along ``axis`` (edges padded with their value)."""
    if width <= 1:
        return image
    kernel = np.ones(width) / width
    half = width // 2

    def smooth(v: np.ndarray) -> np.ndarray:
        return np.convolve(np.pad(v, half, mode="edge"), kernel, mode="valid")[: v.size]

    return np.apply_along_axis(smooth, axis, image)
