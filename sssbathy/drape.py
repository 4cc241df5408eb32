"""Sidescan draping: the seabed point each waterfall pixel images, from navigation and a terrain model.

For ping ``k`` and range bin ``i`` (slant range ``r_i``) on one side, the terrain is sampled
along the across-track line of the sidescan fan (ground step ``step_m``; the fan's along-track
offset ``dz tan(pitch)`` is followed as in :mod:`sssbathy.geometry`). The slant range from the
sonar to each sample, ``r(a) = sqrt(a^2 + l^2 + dz(a)^2)``, is made monotone by a running
maximum, so the first sample reaching ``r_i`` is the first intersection of the range arc with
the terrain. The crossing is interpolated linearly between the two samples that bracket it and
the terrain is read there.

Each pixel gets a code: 0 seabed, 1 water column (before the first bottom return, the nadir
gap), 2 shadow (a nearer sample has a smaller depression angle, so it blocks the ray),
3 no seabed (the arc leaves the terrain, or the terrain has no data there).

This module works from a terrain raster and the recorded navigation only; it shares no code with
the simulator, so draping a simulated survey on its own terrain is an independent check.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sssbathy.raster import Raster
from sssbathy.swath import Swath

SEABED, WATER_COLUMN, SHADOW, NO_SEABED = 0, 1, 2, 3
SIDES = (("port", -1.0), ("starboard", 1.0))


@dataclass
class DrapedLine:
    """Per-pixel seabed of one line, per side, ``(pings, samples)`` nadir first.

    ``depth_m`` is the seabed depth below the surface, ``x``/``y`` its position in the raster's
    CRS, ``code`` one of SEABED, WATER_COLUMN, SHADOW, NO_SEABED (depth is NaN for the last two
    but shadowed pixels keep the depth of the hidden seabed).
    """

    depth_m: dict[str, np.ndarray]
    x: dict[str, np.ndarray]
    y: dict[str, np.ndarray]
    code: dict[str, np.ndarray]

    def altitude_m(self, swath: Swath, side: str) -> np.ndarray:
        """Seabed depth below the sonar for each pixel of ``side``."""
        return self.depth_m[side] - swath.sensor_depth_m[:, None]


def drape_line(swath: Swath, terrain: Raster, step_m: float | None = None, chunk: int = 128) -> DrapedLine:
    """Drape ``swath`` (navigation in the terrain's CRS) on ``terrain``."""
    if swath.crs != terrain.crs:
        swath = swath.to_crs(terrain.crs)
    n = swath.n_samples
    dr = swath.sample_spacing_m
    step = step_m if step_m is not None else min(float(dr.min()) / 2.0, terrain.cell_m)
    max_range = float(swath.slant_range_m.max())
    ground = np.arange(0.0, max_range + step, step)
    out = {key: {side: np.full((swath.n_pings, n), np.nan) for side, _ in SIDES} for key in ("depth", "x", "y")}
    codes = {side: np.full((swath.n_pings, n), NO_SEABED, dtype=np.uint8) for side, _ in SIDES}
    for start in range(0, swath.n_pings, chunk):
        sl = slice(start, min(start + chunk, swath.n_pings))
        for side_name, side in SIDES:
            depth, x, y, code = _drape_chunk(swath, terrain, sl, side, ground)
            out["depth"][side_name][sl], out["x"][side_name][sl], out["y"][side_name][sl] = depth, x, y
            codes[side_name][sl] = code
    return DrapedLine(out["depth"], out["x"], out["y"], codes)


def _drape_chunk(swath: Swath, terrain: Raster, sl: slice, side: float, ground: np.ndarray):
    p = sl.stop - sl.start
    n = swath.n_samples
    heading = np.radians(swath.heading_deg[sl])[:, None]
    tan_pitch = np.tan(np.radians(swath.pitch_deg[sl]))[:, None]
    sx, sy = swath.x[sl][:, None], swath.y[sl][:, None]
    ds = swath.sensor_depth_m[sl][:, None]
    fx, fy = np.sin(heading), np.cos(heading)
    rx, ry = side * np.cos(heading), -side * np.sin(heading)

    def at(a: np.ndarray, along: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        gx = sx + along * fx + a * rx
        gy = sy + along * fy + a * ry
        return gx, gy, terrain.sample(gx, gy)

    a = np.broadcast_to(ground[None, :], (p, ground.size))
    nadir = terrain.sample(sx[:, 0], sy[:, 0])[:, None]
    along = (np.nan_to_num(nadir, nan=0.0) - ds) * tan_pitch
    for _ in range(2):  # the fan's along-track offset follows the depth found
        gx, gy, depth = at(a, along)
        along = np.nan_to_num(depth - ds, nan=0.0) * tan_pitch
    dz = depth - ds
    r = np.sqrt(a**2 + along**2 + dz**2)
    known = np.isfinite(r)
    # Terrain beyond the first gap in the profile is not used: the arc has left the model.
    reach = np.cumprod(known, axis=1).astype(bool)
    r_mono = np.maximum.accumulate(np.where(reach, r, -np.inf), axis=1)

    r_bins = (np.arange(n) + 0.5)[None, :] * swath.sample_spacing_m[sl][:, None]
    # Row-wise searchsorted on the monotone range profile: offset each row so the whole array
    # is one sorted sequence.
    span = float(np.nanmax(np.where(np.isfinite(r_mono), r_mono, 0))) + float(r_bins.max()) + 1.0
    offsets = (np.arange(p) * span)[:, None]
    # Unreached samples (-inf) become -1, below every bin, which keeps each row sorted.
    flat = np.where(np.isfinite(r_mono), r_mono, -1.0) + offsets
    j = np.searchsorted(flat.ravel(), (r_bins + offsets).ravel()).reshape(p, n)
    j = j - (np.arange(p) * ground.size)[:, None]
    found = (j >= 1) & (j < ground.size)
    jj = np.clip(j, 1, ground.size - 1)
    rows = np.arange(p)[:, None]
    r_hi, r_lo = r_mono[rows, jj], r_mono[rows, jj - 1]
    found &= np.isfinite(r_hi) & np.isfinite(r_lo)
    frac = np.clip((r_bins - r_lo) / np.where(r_hi > r_lo, r_hi - r_lo, 1.0), 0.0, 1.0)
    a_hit = ground[jj - 1] + frac * (ground[jj] - ground[jj - 1])
    along_hit = along[rows, jj - 1] + frac * (along[rows, jj] - along[rows, jj - 1])
    hx, hy, hdepth = at(a_hit, along_hit)
    found &= np.isfinite(hdepth)

    first_return = np.nanmin(np.where(reach, r, np.inf), axis=1)[:, None]
    water = r_bins < first_return

    depression = np.arctan2(dz, a)
    blocker = np.minimum.accumulate(np.where(reach, depression, np.inf), axis=1)
    hit_depression = np.arctan2(hdepth - ds, a_hit)
    shadow = found & (hit_depression > blocker[rows, jj - 1] + 1e-6)

    code = np.full((p, n), NO_SEABED, dtype=np.uint8)
    code[found] = SEABED
    code[shadow] = SHADOW
    code[water] = WATER_COLUMN
    keep = found & ~water
    return (np.where(keep, hdepth, np.nan), np.where(keep, hx, np.nan), np.where(keep, hy, np.nan), code)
