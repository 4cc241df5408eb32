"""``estimators.sparse_interp``: no sidescan at all, only the sparse depths interpolated."""

from __future__ import annotations

import numpy as np
from scipy.interpolate import LinearNDInterpolator, NearestNDInterpolator
from scipy.spatial import cKDTree

from sssbathy.errors import DataError
from sssbathy.estimators.flat import bridge_gaps, nadir_depth
from sssbathy.geometry import slant_ranges
from sssbathy.options import StageOptions, option
from sssbathy.products import DepthEstimate, SparseDepth
from sssbathy.stages.base import Estimator
from sssbathy.swath import Swath


class SparseInterpOptions(StageOptions):
    sounding_sigma_m: float = option(0.1, description="uncertainty at a sounding", unit="m", gt=0)
    sigma_per_m: float = option(0.05, description="uncertainty growth per metre of distance to the nearest sounding", unit="m/m", ge=0)
    nadir_anchored: bool = option(
        True,
        description="interpolate depths relative to each ping's own nadir depth over the range beyond the first return "
        "(false: the depths themselves over slant range, the older interpolation)",
    )


class SparseInterpEstimator(Estimator):
    """The "very coarse bathymetry": sparse depths interpolated along and across track, no sidescan.

    Per side, the line's own nadir soundings (at the first return) and every sounding of any line
    associated into the waterfall are interpolated linearly over (along-track distance, range
    beyond the ping's first return), relative to each ping's nadir depth, nearest value outside
    their hull (:func:`sparse_surface`). The uncertainty grows with the distance to the nearest
    sounding.
    """

    name = "estimators.sparse_interp"
    Options = SparseInterpOptions
    options: SparseInterpOptions

    def estimate(self, swath: Swath, sparse: SparseDepth) -> DepthEstimate:
        r_s = slant_ranges(swath)
        out = {}
        for side in ("port", "starboard"):
            dz, distance = sparse_surface(swath, sparse, side, r_s, anchored=self.options.nadir_anchored)
            sigma = self.options.sounding_sigma_m + self.options.sigma_per_m * distance
            valid = (dz > 0) & (dz < r_s)
            depth = np.where(valid, dz + swath.sensor_depth_m[:, None], np.nan)
            out[side] = (depth.astype(np.float32), np.where(valid, sigma, np.nan).astype(np.float32))
        return DepthEstimate(out["port"][0], out["starboard"][0], out["port"][1], out["starboard"][1])


def sparse_surface(swath: Swath, sparse: SparseDepth, side: str, r_s: np.ndarray,
                   anchored: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Depth below the sonar interpolated from the sparse depths over ``r_s`` ``(pings, n)``, and the distance (m) to the nearest sounding.

    Known points: the line's own nadir depth at the first return and every sounding associated
    into ``side`` of the waterfall. The interpolation is anchored on each ping's own nadir depth
    ``h``: what is interpolated is the depth *relative to the ping's nadir depth* over (along-track
    distance, slant range beyond the first return ``r - h``), linearly inside the points' hull and
    nearest outside, and ``h`` is added back. So the first return of every ping gets exactly its
    own nadir depth, and a line with nothing associated gets a flat seabed per ping.

    Why not interpolate the depth itself over (along track, slant range): the nadir points lie on
    the curve ``r = h(along)``, and a pixel just beyond ping ``k``'s first return lies nearer (in
    that plane) to the first returns of the pings where the seabed is deeper, whichever way it
    slopes along track, so near-track depths came out too deep (+0.25 m on the hilly held-out
    survey D1, against +0.02 m for a flat seabed from the same nadir depths).

    ``anchored=False`` is that older interpolation (``h = 0``), which checkpoints whose metadata
    names no prior were trained with. ``r_s`` may be at the line's samples or at coarser range bins. The
    distance is measured in the same plane as the interpolation.
    """
    along = np.r_[0.0, np.cumsum(np.hypot(np.diff(swath.x), np.diff(swath.y)))]
    nadir = bridge_gaps(nadir_depth(swath, sparse) - swath.sensor_depth_m, 10**9)
    has = np.isfinite(nadir)
    # The anchor of every ping: its nadir depth, extended at the ends of the line; 0 (plain slant
    # range) for a line with no nadir depth at all, or when not anchored.
    if anchored and has.any():
        base = np.interp(np.arange(swath.n_pings), np.flatnonzero(has), nadir[has])
    else:
        base = np.zeros(swath.n_pings)
    mask = getattr(sparse.image, f"{side}_mask")
    k, i = np.nonzero(mask)
    native_r = (i + 0.5) * swath.sample_spacing_m[k]
    own = nadir[has] - base[has]  # 0 when anchored: each first return at its own nadir depth
    points = np.concatenate([np.c_[along[k], native_r - base[k]], np.c_[along[has], nadir[has] - base[has]]])
    values = np.concatenate([getattr(sparse.image, side)[k, i].astype(np.float64) - base[k], own])
    if values.size == 0:
        raise DataError(f"{swath.source}: no sparse depth to interpolate")
    query = np.c_[np.repeat(along, r_s.shape[1]), (r_s - base[:, None]).ravel()]
    dz = np.full(len(query), np.nan)
    if values.size >= 3 and np.ptp(points[:, 0]) > 0 and np.ptp(points[:, 1]) > 0:
        try:
            dz = LinearNDInterpolator(points, values)(query)
        except Exception:  # degenerate (collinear) layouts: nearest only
            pass
    nearest = NearestNDInterpolator(points, values)(query)
    dz = np.where(np.isfinite(dz), dz, nearest).reshape(r_s.shape) + base[:, None]
    distance, _ = cKDTree(points).query(query, k=1)
    return dz, distance.reshape(r_s.shape)
