"""The network's inputs and outputs, defined in one place for training and inference.

Channels of a window (pings x range bins, one side, nadir first):

0. intensity: per-range-bin log-ratio normalised intensity (:func:`sssbathy.intensity.normalize`);
1. sparse depth: the associated soundings' depth below the sonar divided by the slant range of
   the ping, 0 where there is none;
2. range coordinate: the pixel's slant range divided by the ping's slant range, ``(i + 0.5) / bins``.
   A fully convolutional network cannot otherwise tell where in the swath a pixel lies, and the
   geometry (a seabed point cannot be further below the sonar than its slant range) depends on it.
   The paper's network has channels 0 and 1 only.

Output: the seabed depth below the sonar *divided by the ping's slant range* (so one model
serves any range setting), and its Laplace scale in the same unit. :func:`to_metres` is the one
place where this becomes metres; the estimator then adds the sensor depth to get depth below the
surface.
"""

from __future__ import annotations

import numpy as np

IN_CHANNELS = 3
OUTPUT_MEANING = "seabed depth below the sonar / slant range (dimensionless); scale: Laplace scale, same unit"


def window_inputs(intensity: np.ndarray, sparse_m: np.ndarray, slant_range_m: np.ndarray) -> np.ndarray:
    """Stack ``(pings, bins)`` intensity and sparse depth (m) into ``(3, pings, bins)`` float32."""
    pings, bins = intensity.shape
    r = np.asarray(slant_range_m, dtype=np.float32).reshape(-1, 1)
    coord = np.broadcast_to(((np.arange(bins) + 0.5) / bins).astype(np.float32)[None, :], (pings, bins))
    return np.stack([intensity.astype(np.float32), (sparse_m / r).astype(np.float32), coord]).astype(np.float32)


def to_metres(value: np.ndarray, slant_range_m: np.ndarray) -> np.ndarray:
    """Network units (per slant range) to metres, per ping (rows)."""
    return value * np.asarray(slant_range_m, dtype=np.float64).reshape(-1, 1)
