"""The network's inputs and outputs, defined in one place for training and inference.

Channels of a window (pings x range bins, one side, nadir first):

0. intensity: per-range-bin log-ratio normalised intensity (:func:`sssbathy.intensity.normalize`);
1. sparse depth: the associated soundings' depth below the sonar divided by the slant range of
   the ping, 0 where there is none (the paper's second channel);
2. sparse prior: the sparse depths (the line's own nadir depth and every associated sounding)
   interpolated over the whole window (:func:`sssbathy.estimators.sparse_interp.sparse_surface`),
   divided by the slant range; 0 where nothing is known (the sidescan-only variant);
3. range coordinate: the pixel's slant range divided by the ping's slant range, ``(i + 0.5) / bins``.

Channels 2 and 3 are not in the paper. A fully convolutional network sees about 130 bins around
a pixel, so far from a sounding it can neither see it nor tell where in the swath it is; these
two channels give every pixel the coarse sparse-depth answer and its position, and the network
predicts the *correction* to that prior from the sidescan: the output is ``prior + network mean``
(the mean head starts at zero, so an untrained network reproduces the sparse interpolation).

Output: seabed depth below the sonar *divided by the ping's slant range* (so one model serves
any range setting), and its Laplace scale in the same unit. :func:`to_metres` is the one place
where this becomes metres; the estimator then adds the sensor depth to get depth below the surface.
"""

from __future__ import annotations

import numpy as np

from sssbathy.products import SparseDepth
from sssbathy.swath import Swath

IN_CHANNELS = 4
OUTPUT_MEANING = "seabed depth below the sonar / slant range = sparse prior + network mean; scale: Laplace scale, same unit"


def window_inputs(intensity: np.ndarray, sparse_m: np.ndarray, prior_m: np.ndarray, slant_range_m: np.ndarray) -> np.ndarray:
    """Stack ``(pings, bins)`` intensity, sparse depth (m) and prior (m) into ``(4, pings, bins)`` float32."""
    pings, bins = intensity.shape
    r = np.asarray(slant_range_m, dtype=np.float32).reshape(-1, 1)
    prior = np.nan_to_num(np.asarray(prior_m, dtype=np.float32) / r, nan=0.0)
    coord = ((np.arange(bins) + 0.5) / bins).astype(np.float32)[None, :]
    return np.stack([
        intensity.astype(np.float32),
        (sparse_m / r).astype(np.float32),
        prior,
        np.broadcast_to(coord, (pings, bins)),
    ]).astype(np.float32)


def sparse_prior(swath: Swath, sparse: SparseDepth, side: str, bins: int) -> np.ndarray:
    """The sparse depths interpolated over one side at ``bins`` range bins (m below the sonar); 0 if none."""
    from sssbathy.errors import DataError
    from sssbathy.estimators.sparse_interp import sparse_surface

    r_bins = (np.arange(bins) + 0.5)[None, :] * (swath.slant_range_m / bins)[:, None]
    try:
        dz, _ = sparse_surface(swath, sparse, side, r_bins)
    except DataError:
        return np.zeros(r_bins.shape, np.float32)
    return dz.astype(np.float32)


def to_metres(value: np.ndarray, slant_range_m: np.ndarray) -> np.ndarray:
    """Network units (per slant range) to metres, per ping (rows)."""
    return value * np.asarray(slant_range_m, dtype=np.float64).reshape(-1, 1)
