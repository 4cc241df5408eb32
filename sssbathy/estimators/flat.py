"""``estimators.flat``: the flat-seabed assumption of classic sidescan mosaicking."""

from __future__ import annotations

import numpy as np

from sssbathy.errors import DataError
from sssbathy.geometry import slant_ranges
from sssbathy.interpolation import bridge_gaps, nadir_depth
from sssbathy.options import StageOptions, option
from sssbathy.products import DepthEstimate, SparseDepth
from sssbathy.stages.base import Estimator
from sssbathy.swath import Swath


class FlatOptions(StageOptions):
    nadir_sigma_m: float = option(
        0.1, description="uncertainty of the nadir depth the seabed is assumed flat at", unit="m", gt=0
    )
    slope_prior_deg: float = option(
        2.0,
        description="typical unknown seabed slope; the depth uncertainty grows as ground range x tan(slope)",
        unit="deg",
        ge=0,
        lt=45,
    )
    max_gap_pings: int = option(
        50, description="nadir-depth gaps up to this many pings are bridged by linear interpolation", unit="pings", ge=0
    )


class FlatEstimator(Estimator):
    """Every pixel of a ping at that ping's nadir depth; uncertainty grows with ground range.

    The nadir depth comes from the line's own soundings (e.g. ``sparse.altimeter``); a line that
    has none (``fraction`` < 1) uses the nearest-to-nadir soundings of other lines associated
    into its waterfall. Short gaps are interpolated along track; pings in longer gaps get no
    estimate.
    """

    name = "estimators.flat"
    Options = FlatOptions
    options: FlatOptions

    def estimate(self, swath: Swath, sparse: SparseDepth) -> DepthEstimate:
        nadir = bridge_gaps(nadir_depth(swath, sparse), self.options.max_gap_pings)
        if not np.isfinite(nadir).any():
            raise DataError(
                f"estimators.flat: {swath.source}: no nadir depth for any ping from {sparse.soundings.source} "
                "(and no associated soundings near nadir)"
            )
        depth = np.repeat(nadir[:, None], swath.n_samples, axis=1)
        dz = nadir - swath.sensor_depth_m
        r_s = slant_ranges(swath)
        with np.errstate(invalid="ignore"):
            ground = np.sqrt(np.clip(r_s**2 - dz[:, None] ** 2, 0.0, None))
        sigma = np.hypot(self.options.nadir_sigma_m, ground * np.tan(np.radians(self.options.slope_prior_deg)))
        sigma = np.where(np.isfinite(depth), sigma, np.nan)
        depth32, sigma32 = depth.astype(np.float32), sigma.astype(np.float32)
        return DepthEstimate(depth32, depth32.copy(), sigma32, sigma32.copy())
