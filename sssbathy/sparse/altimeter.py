"""``sparse.altimeter``: one sounding per ping under the sensor, from sensor depth + altitude."""

from __future__ import annotations

import numpy as np

from sssbathy.options import StageOptions, option
from sssbathy.products import Soundings
from sssbathy.stages.base import SparseSource
from sssbathy.swath import Swath


class AltimeterOptions(StageOptions):
    sigma_m: float = option(0.1, description="one-sigma uncertainty of an altimeter sounding", unit="m", gt=0)
    min_altitude_m: float = option(
        0.2, description="altitudes below this are treated as dropouts", unit="m", ge=0
    )
    max_altitude_m: float = option(
        500.0, description="altitudes above this are treated as dropouts", unit="m", gt=0
    )


class AltimeterSource(SparseSource):
    """Soundings at nadir from the recorded sensor depth plus altitude (one per ping with an altitude)."""

    name = "sparse.altimeter"
    Options = AltimeterOptions
    options: AltimeterOptions

    def soundings(self, swath: Swath) -> Soundings:
        altitude = swath.altitude_m
        with np.errstate(invalid="ignore"):
            good = (
                np.isfinite(altitude)
                & (altitude >= self.options.min_altitude_m)
                & (altitude <= self.options.max_altitude_m)
                & np.isfinite(swath.sensor_depth_m)
            )
        depth = swath.sensor_depth_m + altitude
        ping = np.flatnonzero(good)
        return Soundings(
            x=swath.x[ping],
            y=swath.y[ping],
            depth_m=depth[ping],
            sigma_m=np.full(ping.size, self.options.sigma_m),
            ping=ping,
            source=self.name,
            nadir_depth_m=np.where(good, depth, np.nan),
        )
