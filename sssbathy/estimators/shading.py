"""``estimators.shading``: model-based shape from shading, the classic pre-learning baseline.

After Li and Pai (1991) and Coiras et al. (2007), simplified: each side's normalised intensity
(:mod:`sssbathy.intensity`, intensity over the line's per-range median, which stands for the
flat-seabed return at that range) is read as the ratio of a Lambert-type law ``cos^n`` at the
true and at the flat-seabed incidence angle:

    q = (cos(theta0 - alpha) / cos(theta0))^n,    cos(theta0) = h / r

so the across-track slope ``alpha`` (positive when the seabed rises away from the sonar, i.e.
faces it) is ``theta0 - arccos(cos(theta0) q^(1/n))``. Starting at the nadir altitude ``h``
from the sparse source, the depth below the sonar is integrated outward in ground range,
``d(dz)/da = -tan(alpha)``. Intensities are smoothed first (speckle would otherwise random-walk
the integral), slopes are limited, and within ``min_incidence_deg`` of nadir, where the
inversion is ill-posed (``cos(theta0)`` near 1, and the specular return breaks the law), the seabed
is taken as flat. The uncertainty grows with the integrated ground range.
"""

from __future__ import annotations

import numpy as np

from sssbathy.errors import DataError
from sssbathy.interpolation import nadir_altitude
from sssbathy.intensity import downsample_bins, normalize, running_mean
from sssbathy.options import StageOptions, option
from sssbathy.products import DepthEstimate, SparseDepth
from sssbathy.stages.base import Estimator
from sssbathy.swath import Swath


class ShadingOptions(StageOptions):
    exponent: float = option(2.0, description="exponent n of the assumed cos^n scattering law", gt=0)
    bins: int = option(256, description="range bins the integration runs on", unit="bins", ge=16)
    smoothing_pings: int = option(9, description="along-track smoothing of the intensity before inversion", unit="pings", ge=1)
    max_slope_deg: float = option(15.0, description="slopes are limited to this", unit="deg", gt=0, lt=89)
    min_incidence_deg: float = option(
        30.0, description="nearer nadir than this flat-seabed incidence the seabed is taken as flat (the inversion is ill-posed there)",
        unit="deg", ge=0, lt=89)
    nadir_sigma_m: float = option(0.1, description="uncertainty at nadir", unit="m", gt=0)
    sigma_per_m: float = option(0.04, description="uncertainty growth per metre of integrated ground range", unit="m/m", ge=0)


class ShadingEstimator(Estimator):
    """Lambertian shape from shading integrated outward from the nadir depth (no learning)."""

    name = "estimators.shading"
    Options = ShadingOptions
    options: ShadingOptions

    def estimate(self, swath: Swath, sparse: SparseDepth) -> DepthEstimate:
        o = self.options
        h = nadir_altitude(swath, sparse)
        if not np.isfinite(h).any():
            raise DataError(f"estimators.shading: {swath.source}: no nadir depth to integrate from")
        h = np.where(np.isfinite(h), h, np.nanmedian(h))
        r_bins = (np.arange(o.bins) + 0.5)[None, :] * (swath.slant_range_m / o.bins)[:, None]
        r_native = (np.arange(swath.n_samples) + 0.5) / swath.n_samples
        grid = (np.arange(o.bins) + 0.5) / o.bins
        out = {}
        limit = np.radians(o.max_slope_deg)
        for side in ("port", "starboard"):
            # Smooth in the log domain: the per-bin median then maps to q = 1 and speckle averages out
            # symmetrically instead of biasing every slope towards the sonar.
            log_q = normalize(downsample_bins(getattr(swath, side), o.bins)).astype(np.float64)
            log_q = running_mean(log_q, o.smoothing_pings, axis=0)
            q = np.exp(log_q)
            dz = np.full(r_bins.shape, np.nan)
            ground = np.zeros(swath.n_pings)
            current = h.copy()
            last_a = np.zeros(swath.n_pings)
            for b in range(o.bins):
                r = r_bins[:, b]
                beyond = r > current
                a = np.sqrt(np.where(beyond, r**2 - current**2, 0.0))
                cos0 = np.clip(current / np.maximum(r, 1e-6), 0.0, 1.0)
                theta0 = np.arccos(cos0)
                inner = np.clip(cos0 * q[:, b] ** (1.0 / o.exponent), -1.0, 1.0)
                alpha = np.clip(theta0 - np.arccos(inner), -limit, limit)
                # Near nadir cos(theta0) ~ 1 and any brightening saturates the inversion.
                alpha = np.where(theta0 < np.radians(o.min_incidence_deg), 0.0, alpha)
                step = np.where(beyond, np.maximum(a - last_a, 0.0), 0.0)
                current = np.where(beyond, current - np.tan(alpha) * step, current)
                ground += step
                last_a = np.where(beyond, a, last_a)
                dz[:, b] = np.where(beyond, current, np.nan)
            sigma = o.nadir_sigma_m + o.sigma_per_m * np.sqrt(np.maximum(r_bins**2 - h[:, None] ** 2, 0))
            dz_full = np.stack([np.interp(r_native, grid, row, left=np.nan) for row in dz])
            sd_full = np.stack([np.interp(r_native, grid, row) for row in sigma])
            r_s = r_native[None, :] * swath.slant_range_m[:, None]
            valid = np.isfinite(dz_full) & (dz_full > 0) & (dz_full < r_s)
            depth = np.where(valid, dz_full + swath.sensor_depth_m[:, None], np.nan)
            out[side] = (depth.astype(np.float32), np.where(valid, sd_full, np.nan).astype(np.float32))
        return DepthEstimate(out["port"][0], out["starboard"][0], out["port"][1], out["starboard"][1])
