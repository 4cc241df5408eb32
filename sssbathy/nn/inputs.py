"""The network's inputs and outputs, defined in one place for training and inference.

Channels of a window (pings x range bins, one side, nadir first):

0. intensity: per-range-bin log-ratio normalised intensity (:func:`sssbathy.intensity.normalize`);
1. sparse depth: the associated soundings' depth below the sonar divided by the slant range of
   the ping, 0 where there is none (the paper's second channel);
2. nadir prior: the ping's own seabed depth below the sonar under the track (from the sparse
   source, e.g. the altimeter), divided by the slant range and repeated across the whole ping;
   0 where the ping has none;
3. range coordinate: the pixel's slant range divided by the ping's slant range, ``(i + 0.5) / bins``.

Channels 2 and 3 are not in the paper. A fully convolutional network sees about 130 bins around
a pixel, so at far range it can neither see the nadir sounding nor tell where in the swath it is;
these two channels give every pixel the flat-seabed answer and its position, and the network
predicts the *correction* to the prior: the output is ``prior + network mean``.

Output: seabed depth below the sonar *divided by the ping's slant range* (so one model serves
any range setting), and its Laplace scale in the same unit. :func:`to_metres` is the one place
where this becomes metres; the estimator then adds the sensor depth to get depth below the surface.
"""

from __future__ import annotations

import numpy as np

from sssbathy.products import SparseDepth
from sssbathy.swath import Swath

IN_CHANNELS = 4
OUTPUT_MEANING = "seabed depth below the sonar / slant range = nadir prior + network mean; scale: Laplace scale, same unit"


def window_inputs(intensity: np.ndarray, sparse_m: np.ndarray, prior_m: np.ndarray, slant_range_m: np.ndarray) -> np.ndarray:
    """Stack ``(pings, bins)`` intensity and sparse depth (m) and ``(pings,)`` prior (m) into ``(4, pings, bins)``."""
    pings, bins = intensity.shape
    r = np.asarray(slant_range_m, dtype=np.float32).reshape(-1, 1)
    prior = np.nan_to_num(np.asarray(prior_m, dtype=np.float32).reshape(-1, 1) / r, nan=0.0)
    coord = ((np.arange(bins) + 0.5) / bins).astype(np.float32)[None, :]
    return np.stack([
        intensity.astype(np.float32),
        (sparse_m / r).astype(np.float32),
        np.broadcast_to(prior, (pings, bins)),
        np.broadcast_to(coord, (pings, bins)),
    ]).astype(np.float32)


def nadir_prior(swath: Swath, sparse: SparseDepth, max_gap_pings: int = 200) -> np.ndarray:
    """Per-ping seabed depth below the sonar under the track (m), NaN where unknown.

    From the line's own soundings; a line without any (``fraction`` < 1) takes the associated
    sounding nearest to nadir of each ping. Gaps up to ``max_gap_pings`` are interpolated.
    """
    from sssbathy.estimators.flat import bridge_gaps, nadir_from_image

    depth = sparse.soundings.nadir_depth_m
    if not np.isfinite(depth).any():
        depth = nadir_from_image(swath, sparse.image)
    return bridge_gaps(depth - swath.sensor_depth_m, max_gap_pings)


def to_metres(value: np.ndarray, slant_range_m: np.ndarray) -> np.ndarray:
    """Network units (per slant range) to metres, per ping (rows)."""
    return value * np.asarray(slant_range_m, dtype=np.float64).reshape(-1, 1)
