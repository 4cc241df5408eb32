"""The network's inputs and outputs, defined in one place for training and inference.

Channels of a window (pings x range bins, one side, nadir first):

0. intensity: per-range-bin log-ratio normalised intensity (:func:`sssbathy.intensity.normalize`);
1. sparse depth: the associated soundings' depth below the sonar divided by the slant range of
   the ping, 0 where there is none (the paper's second channel);
2. sparse prior: the sparse depths (the line's own nadir depth and every associated sounding)
   interpolated over the whole window (:func:`sssbathy.interpolation.sparse_surface`),
   divided by the slant range; 0 where nothing is known (the sidescan-only variant). Two
   interpolations exist (:data:`PRIORS`): ``nadir-anchored`` (relative to each ping's nadir depth,
   the default since it is unbiased next to the track) and ``slant-range`` (the first one); a
   dataset and a checkpoint record which one they were made with, and the estimator uses that one;
3. range coordinate: the pixel's slant range divided by the ping's slant range, ``(i + 0.5) / bins``;
4. distance to the nearest known sparse depth (in along-track metres x slant-range metres),
   divided by the slant range and clipped to 1; 1 where nothing is known.

Channels 2 to 4 are not in the paper. A fully convolutional network sees about 130 bins around
a pixel, so far from a sounding it can neither see it nor tell where in the swath it is; these
two channels give every pixel the coarse sparse-depth answer and its position, and the network
predicts the *correction* to that prior from the sidescan: the output is ``prior + network mean``
(the mean head starts at zero, so an untrained network reproduces the sparse interpolation).
Channel 4 is there for the uncertainty: how far the prior is from anything measured is what
mostly decides how wrong it can be, and a network that cannot see it (a sounding 100 bins away
is outside its receptive field) cannot make its sigma grow with it, so the fuser's weights would
not prefer the near-track estimate of one line over the far-range estimate of another.

Output: seabed depth below the sonar *divided by the ping's slant range* (so one model serves
any range setting), and its Laplace scale in the same unit. :func:`to_metres` is the one place
where this becomes metres; the estimator then adds the sensor depth to get depth below the surface.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sssbathy.errors import DataError
from sssbathy.intensity import downsample_bins, downsample_mean_valid, normalize
from sssbathy.interpolation import sparse_surface
from sssbathy.products import SparseDepth
from sssbathy.swath import Swath

IN_CHANNELS = 5
PRIOR_CHANNEL = 2  # the sparse prior, to which the network's mean is a correction
PRIORS = ("nadir-anchored", "slant-range")
DEFAULT_PRIOR = "nadir-anchored"
# What a dataset or checkpoint that names no prior was made with (they predate the choice).
LEGACY_PRIOR = "slant-range"
OUTPUT_MEANING = "seabed depth below the sonar / slant range = sparse prior + network mean; scale: Laplace scale, same unit"


def window_inputs(intensity: np.ndarray, sparse_m: np.ndarray, prior_m: np.ndarray, distance_m: np.ndarray,
                  slant_range_m: np.ndarray | float) -> np.ndarray:
    """Stack ``(pings, bins)`` intensity, sparse depth (m), prior (m) and distance to it (m) into ``(5, pings, bins)`` float32.

    ``slant_range_m`` is per ping (or one value for all); ``prior_m`` is 0 and ``distance_m``
    infinite where nothing is known.
    """
    pings, bins = intensity.shape
    r = np.broadcast_to(np.asarray(slant_range_m, dtype=np.float32).reshape(-1, 1), (pings, 1))
    prior = np.nan_to_num(np.asarray(prior_m, dtype=np.float32) / r, nan=0.0)
    distance = np.nan_to_num(np.asarray(distance_m, dtype=np.float32) / r, nan=1.0, posinf=1.0)
    coord = ((np.arange(bins) + 0.5) / bins).astype(np.float32)[None, :]
    return np.stack([
        intensity.astype(np.float32),
        (np.asarray(sparse_m, dtype=np.float32) / r),
        prior,
        np.broadcast_to(coord, (pings, bins)),
        np.clip(distance, 0.0, 1.0),
    ]).astype(np.float32)


def no_prior(shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """Prior and distance channels (in metres) when no sparse depth is used: 0 and infinitely far."""
    return np.zeros(shape, np.float32), np.full(shape, np.inf, np.float32)


@dataclass(frozen=True)
class SideInputs:
    """One side of a line at the network's range bins, before windowing: what :func:`window_inputs` stacks."""

    intensity: np.ndarray
    sparse_m: np.ndarray
    prior_m: np.ndarray
    distance_m: np.ndarray


def side_inputs(swath: Swath, sparse: SparseDepth | None, side: str, bins: int, prior: str = DEFAULT_PRIOR) -> SideInputs:
    """The network's inputs of one side of ``swath`` at ``bins`` range bins, the same for a training
    dataset and for inference; ``sparse`` None: the sidescan-only inputs (no sparse depth, no prior)."""
    intensity = normalize(downsample_bins(getattr(swath, side), bins))
    if sparse is None:
        return SideInputs(intensity, np.zeros_like(intensity), *no_prior(intensity.shape))
    sparse_bins, _ = downsample_mean_valid(getattr(sparse.image, side), getattr(sparse.image, f"{side}_mask"), bins, min_share=1e-9)
    return SideInputs(intensity, sparse_bins, *sparse_prior(swath, sparse, side, bins, prior))


def sparse_prior(swath: Swath, sparse: SparseDepth, side: str, bins: int,
                 prior: str = DEFAULT_PRIOR) -> tuple[np.ndarray, np.ndarray]:
    """The sparse depths interpolated over one side at ``bins`` range bins (m below the sonar), and the distance (m) to the nearest.

    ``prior`` is one of :data:`PRIORS`. Without any sparse depth: :func:`no_prior`.
    """
    r_bins = (np.arange(bins) + 0.5)[None, :] * (swath.slant_range_m / bins)[:, None]
    try:
        dz, distance = sparse_surface(swath, sparse, side, r_bins, anchored=check_prior(prior) == "nadir-anchored")
    except DataError:
        return no_prior(r_bins.shape)
    return dz.astype(np.float32), distance.astype(np.float32)


def check_prior(prior: str) -> str:
    """``prior`` if it is one of :data:`PRIORS`; ValueError otherwise."""
    if prior not in PRIORS:
        raise ValueError(f"unknown sparse prior {prior!r}; choose one of {', '.join(PRIORS)}")
    return prior


def recorded_prior(meta: dict) -> str:
    """The prior a dataset's ``meta.json`` or a checkpoint's metadata names (:data:`LEGACY_PRIOR` when it names none)."""
    return str(meta.get("prior", LEGACY_PRIOR))


def to_metres(value: np.ndarray, slant_range_m: np.ndarray) -> np.ndarray:
    """Network units (per slant range) to metres, per ping (rows)."""
    return value * np.asarray(slant_range_m, dtype=np.float64).reshape(-1, 1)
