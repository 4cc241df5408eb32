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


class SparseInterpEstimator(Estimator):
    """The "very coarse bathymetry": sparse depths interpolated along and across track, no sidescan.

    Per side, the line's own nadir soundings (at the first return) and every sounding of any line
    associated into the waterfall are interpolated linearly over (along-track distance, slant
    range), nearest value outside their hull. The uncertainty grows with the distance to the
    nearest sounding.
    """

    name = "estimators.sparse_interp"
    Options = SparseInterpOptions
    options: SparseInterpOptions

    def estimate(self, swath: Swath, sparse: SparseDepth) -> DepthEstimate:
        r_s = slant_ranges(swath)
        out = {}
        for side in ("port", "starboard"):
            dz, distance = sparse_surface(swath, sparse, side, r_s)
            sigma = self.options.sounding_sigma_m + self.options.sigma_per_m * distance
            valid = (dz > 0) & (dz < r_s)
            depth = np.where(valid, dz + swath.sensor_depth_m[:, None], np.nan)
            out[side] = (depth.astype(np.float32), np.where(valid, sigma, np.nan).astype(np.float32))
        return DepthEstimate(out["port"][0], out["starboard"][0], out["port"][1], out["starboard"][1])


def sparse_surface(swath: Swath, sparse: SparseDepth, side: str, r_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Depth below the sonar interpolated from the sparse depths over ``r_s`` ``(pings, n)``, and the distance (m) to the nearest sounding.

    Known points: the line's own nadir depth at the first return (``r = dz``) and every sounding
    associated into ``side`` of the waterfall, in (along-track distance, slant range); linear
    interpolation inside their hull, nearest outside. ``r_s`` may be at the line's samples or at
    coarser range bins.
    """
    along = np.r_[0.0, np.cumsum(np.hypot(np.diff(swath.x), np.diff(swath.y)))]
    nadir = bridge_gaps(nadir_depth(swath, sparse) - swath.sensor_depth_m, 10**9)
    mask = getattr(sparse.image, f"{side}_mask")
    k, i = np.nonzero(mask)
    native_r = (i + 0.5) * swath.sample_spacing_m[k]
    has = np.isfinite(nadir)
    points = np.concatenate([np.c_[along[k], native_r], np.c_[along[has], nadir[has]]])
    values = np.concatenate([getattr(sparse.image, side)[k, i].astype(np.float64), nadir[has]])
    if values.size == 0:
        raise DataError(f"{swath.source}: no sparse depth to interpolate")
    query = np.c_[np.repeat(along, r_s.shape[1]), r_s.ravel()]
    dz = np.full(len(query), np.nan)
    if values.size >= 3 and np.ptp(points[:, 0]) > 0 and np.ptp(points[:, 1]) > 0:
        try:
            dz = LinearNDInterpolator(points, values)(query)
        except Exception:  # degenerate (collinear) layouts: nearest only
            pass
    nearest = NearestNDInterpolator(points, values)(query)
    dz = np.where(np.isfinite(dz), dz, nearest).reshape(r_s.shape)
    distance, _ = cKDTree(points).query(query, k=1)
    return dz, distance.reshape(r_s.shape)
