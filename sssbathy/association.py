"""Associating soundings from every line of a survey into one line's waterfall (the sparse-depth image).

A sounding at map position ``(x, y)`` and depth ``d`` is imaged by ping ``k`` of a line when it
lies in that ping's fan: its along-track offset from the sonar, corrected for the fan's pitch
tilt (``dz tan(pitch)``), is within the beam footprint, and its slant range is within the
recorded range. The pixel that images it is then the side given by the sign of its across-track
offset and the range bin ``floor(r_s / dr)`` with ``r_s = sqrt(across^2 + along^2 + dz^2)``; that
pixel gets the sounding's depth relative to the sonar, ``dz = d - sensor_depth_k``. Soundings under
the track itself (|across| below one range bin, e.g. the line's own altimeter) go to the first
bottom return on both sides. Several soundings in one pixel are averaged.

The candidate ping of each sounding comes from a k-d tree over the ping positions (the nearest
ping to a point beside a track is the one whose fan passes through it; for a pitched fan the
point is first moved back by the fan's offset), refined over the neighbouring pings; so a survey of tens of lines and hundreds of thousands of soundings takes
seconds, not a loop over all pairs.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from sssbathy.products import Soundings, SparseImage
from sssbathy.swath import Swath


def concat_soundings(items: list[Soundings]) -> Soundings:
    """One table of the soundings of several lines (``ping`` keeps each line's own index)."""
    if not items:
        empty = np.zeros(0)
        return Soundings(empty, empty, empty, empty, np.zeros(0, int), "none", empty)
    return Soundings(
        x=np.concatenate([s.x for s in items]),
        y=np.concatenate([s.y for s in items]),
        depth_m=np.concatenate([s.depth_m for s in items]),
        sigma_m=np.concatenate([s.sigma_m for s in items]),
        ping=np.concatenate([s.ping for s in items]),
        source=items[0].source,
        nadir_depth_m=np.zeros(0),
    )


def associate(swath: Swath, soundings: Soundings, beamwidth_deg: float = 1.0, neighbours: int = 3) -> SparseImage:
    """The sparse-depth image of ``swath`` from ``soundings`` (both in the same projected CRS)."""
    image = SparseImage.empty(swath)
    if soundings.count == 0 or swath.n_pings < 2:
        return image
    positions = np.c_[swath.x, swath.y]
    reach = float(swath.slant_range_m.max())
    tree = cKDTree(positions)
    dist, nearest = tree.query(np.c_[soundings.x, soundings.y], k=1, distance_upper_bound=reach)
    close = np.isfinite(dist)
    if not close.any():
        return image
    sx, sy, sd = soundings.x[close], soundings.y[close], soundings.depth_m[close]
    k0 = nearest[close]
    heading = np.radians(swath.heading_deg)
    # A pitched fan passes dz tan(pitch) ahead of the sonar: look again from the point moved back
    # by that offset (taken at the first guess), which finds the right ping even for an AUV
    # pitched 20 deg, where the offset spans tens of pings.
    shift = (sd - swath.sensor_depth_m[k0]) * np.tan(np.radians(swath.pitch_deg[k0]))
    _, k0 = tree.query(np.c_[sx - shift * np.sin(heading[k0]), sy - shift * np.cos(heading[k0])], k=1)

    spacing = np.r_[np.hypot(*np.diff(positions, axis=0).T), 0.0]
    spacing[-1] = spacing[-2]
    best_k = k0.copy()
    best_along = np.full(k0.size, np.inf)
    for offset in range(-neighbours, neighbours + 1):
        k = np.clip(k0 + offset, 0, swath.n_pings - 1)
        along = _along(swath, heading, k, sx, sy, sd)
        better = np.abs(along) < np.abs(best_along)
        best_k[better], best_along[better] = k[better], along[better]
    k = best_k
    dx, dy = sx - swath.x[k], sy - swath.y[k]
    across = dx * np.cos(heading[k]) - dy * np.sin(heading[k])
    dz = sd - swath.sensor_depth_m[k]
    raw_along = dx * np.sin(heading[k]) + dy * np.cos(heading[k])
    r_s = np.sqrt(across**2 + raw_along**2 + dz**2)
    footprint = np.maximum(0.5 * np.maximum(spacing[k], 1e-3), r_s * np.tan(np.radians(beamwidth_deg) / 2))
    dr = swath.sample_spacing_m[k]
    bins = np.floor(r_s / dr).astype(np.int64)
    ok = (np.abs(best_along) <= footprint) & (dz > 0) & (r_s < swath.slant_range_m[k]) & (bins < swath.n_samples)

    sums = {side: np.zeros(swath.port.size) for side in ("port", "starboard")}
    counts = {side: np.zeros(swath.port.size) for side in ("port", "starboard")}
    under_track = np.abs(across) < dr
    for side, sign in (("port", -1.0), ("starboard", 1.0)):
        use = ok & ((np.sign(across) == sign) | under_track)
        flat = k[use] * swath.n_samples + bins[use]
        sums[side] += np.bincount(flat, weights=dz[use], minlength=swath.port.size)
        counts[side] += np.bincount(flat, minlength=swath.port.size)
    for side in ("port", "starboard"):
        c = counts[side].reshape(swath.port.shape)
        mean = np.where(c > 0, sums[side].reshape(swath.port.shape) / np.maximum(c, 1), 0.0)
        setattr(image, side, mean.astype(np.float32))
        setattr(image, f"{side}_mask", c > 0)
    image.count = int(ok.sum())
    return image


def _along(swath: Swath, heading: np.ndarray, k: np.ndarray, x: np.ndarray, y: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """Along-track offset of points from ping ``k``'s (pitch-tilted) fan plane."""
    dx, dy = x - swath.x[k], y - swath.y[k]
    along = dx * np.sin(heading[k]) + dy * np.cos(heading[k])
    dz = depth - swath.sensor_depth_m[k]
    return along - dz * np.tan(np.radians(swath.pitch_deg[k]))
