"""Placing waterfall pixels on the seabed: slant range, ground range, attitude and navigation.

For ping ``k`` and sample ``i`` on one side:

- slant range ``r_s = (i + 0.5) * dr_k`` with ``dr_k = slant_range_k / samples``
  (``r_s = c t / 2``: the half-sound-speed convention is resolved by the readers);
- the seabed lies ``dz = d - d_s`` below the sonar for an estimated depth ``d`` and sensor depth
  ``d_s``;
- the sidescan fan is the plane through the sonar perpendicular to the vehicle's forward axis.
  With pitch ``theta`` (nose up positive) the fan's down direction tilts forward, so the point is
  ``along = dz tan(theta)`` ahead and ``across = sqrt(r_s^2 - (dz / cos(theta))^2)`` to the side
  (at zero pitch this is the paper's ``r_g = sqrt(r_s^2 - (h - h_p)^2)``). Roll turns the fan
  within its own plane and so changes which part of the fan is lit, not where a range arc meets
  the seabed, so it does not enter the placement;
- the offsets are rotated by the heading (clockwise from grid north) and added to the position.

Pixels with ``r_s`` not beyond ``dz / cos(theta)`` are in the water column before the first
bottom return and are not placed.
"""

from __future__ import annotations

import numpy as np

from sssbathy.products import DepthEstimate, PlacedPoints
from sssbathy.swath import Swath

STARBOARD = 1.0
PORT = -1.0


def slant_ranges(swath: Swath) -> np.ndarray:
    """``(pings, samples)`` slant range of every sample, metres."""
    return (np.arange(swath.n_samples) + 0.5)[None, :] * swath.sample_spacing_m[:, None]


def ground_offsets(
    swath: Swath, depth_m: np.ndarray, slant_m: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Along- and across-track offsets (metres) of each pixel on the seabed, and a validity mask.

    ``depth_m`` is ``(pings, samples)`` depth below the surface (NaN where unknown).
    """
    r_s = slant_ranges(swath) if slant_m is None else slant_m
    pitch = np.radians(swath.pitch_deg)[:, None]
    dz = depth_m - swath.sensor_depth_m[:, None]
    vertical = dz / np.cos(pitch)
    with np.errstate(invalid="ignore"):
        valid = np.isfinite(dz) & (dz > 0) & (r_s > vertical) & (r_s <= swath.slant_range_m[:, None])
    across = np.sqrt(np.where(valid, r_s**2 - vertical**2, 0.0))
    along = np.where(valid, dz * np.tan(pitch), 0.0)
    return along, across, valid


def to_map(
    swath: Swath, along: np.ndarray, across: np.ndarray, side: float
) -> tuple[np.ndarray, np.ndarray]:
    """Map coordinates of points given as along/across offsets (broadcast against pings)."""
    heading = np.radians(swath.heading_deg)
    sin_h, cos_h = np.sin(heading), np.cos(heading)
    if along.ndim == 2:
        sin_h, cos_h = sin_h[:, None], cos_h[:, None]
        x0, y0 = swath.x[:, None], swath.y[:, None]
    else:
        x0, y0 = swath.x, swath.y
    # forward = (sin h, cos h); starboard = (cos h, -sin h) in (east, north)
    east = x0 + along * sin_h + side * across * cos_h
    north = y0 + along * cos_h - side * across * sin_h
    return east, north


def place(swath: Swath, estimate: DepthEstimate) -> PlacedPoints:
    """All seabed points of a line with an estimated depth, both sides, as flat arrays."""
    r_s = slant_ranges(swath)
    parts: list[tuple[np.ndarray, ...]] = []
    for side, depth, sigma in (
        (PORT, estimate.port_depth_m, estimate.port_sigma_m),
        (STARBOARD, estimate.starboard_depth_m, estimate.starboard_sigma_m),
    ):
        along, across, valid = ground_offsets(swath, depth, r_s)
        valid &= np.isfinite(sigma) & (sigma > 0)
        east, north = to_map(swath, along, across, side)
        parts.append((east[valid], north[valid], depth[valid], sigma[valid]))
    x, y, d, s = (np.concatenate(items) for items in zip(*parts))
    return PlacedPoints(x=x, y=y, depth_m=d.astype(np.float64), sigma_m=s.astype(np.float64))
