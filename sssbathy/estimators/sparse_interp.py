"""``estimators.sparse_interp``: no sidescan at all, only the sparse depths interpolated."""

from __future__ import annotations

import numpy as np

from sssbathy.geometry import slant_ranges
from sssbathy.interpolation import sparse_surface
from sssbathy.options import StageOptions, option
from sssbathy.products import DepthEstimate, SparseDepth
from sssbathy.stages.base import Estimator
from sssbathy.swath import Swath


class SparseInterpOptions(StageOptions):
    sounding_sigma_m: float = option(0.1, description="uncertainty at a sounding", unit="m", gt=0)
    sigma_per_m: float = option(0.05, description="uncertainty growth per metre of distance to the nearest sounding", unit="m/m", ge=0)
    nadir_anchored: bool = option(
        True,
        description="interpolate depths relative to each ping's own nadir depth over the range beyond the first return, "
        "as the network's prior does (false: the depths themselves over slant range, the older interpolation)",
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

    def depth_at(self, swath: Swath, sparse: SparseDepth, side: str, pings: np.ndarray, samples: np.ndarray) -> np.ndarray:
        """The depth :meth:`estimate` gives at pixels ``(pings[j], samples[j])`` of ``side``, computed at those pixels only."""
        r = (samples + 0.5) * swath.sample_spacing_m[pings]
        dz, _ = sparse_surface(swath, sparse, side, r, anchored=self.options.nadir_anchored, pings=pings)
        return np.where((dz > 0) & (dz < r), dz + swath.sensor_depth_m[pings], np.nan)
