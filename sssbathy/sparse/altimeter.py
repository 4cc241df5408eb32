"""``sparse.altimeter``: one sounding per ping under the sensor, from sensor depth + altitude."""

from __future__ import annotations

import numpy as np

from sssbathy.options import option
from sssbathy.products import Soundings
from sssbathy.sparse.base import SparseOptions, SparseSourceBase, nadir_soundings
from sssbathy.swath import Swath


class AltimeterOptions(SparseOptions):
    sigma_m: float = option(0.1, description="one-sigma uncertainty of an altimeter sounding", unit="m", gt=0)
    min_altitude_m: float = option(0.2, description="altitudes below this are treated as dropouts", unit="m", ge=0)
    max_altitude_m: float = option(500.0, description="altitudes above this are treated as dropouts", unit="m", gt=0)


class AltimeterSource(SparseSourceBase):
    """Soundings at nadir from the recorded sensor depth plus altitude (one per ping with an altitude).

    Dropouts (missing, or outside ``min_altitude_m``-``max_altitude_m``) give no sounding.
    """

    name = "sparse.altimeter"
    Options = AltimeterOptions
    options: AltimeterOptions

    def measure(self, swath: Swath) -> Soundings:
        altitude = swath.altitude_m
        with np.errstate(invalid="ignore"):
            good = np.isfinite(altitude) & (altitude >= self.options.min_altitude_m) & (altitude <= self.options.max_altitude_m)
        return nadir_soundings(swath, np.where(good, altitude, np.nan), np.full(swath.n_pings, self.options.sigma_m), self.name)
