"""``sparse.altimeter``: one sounding per ping under the sensor, from sensor depth + altitude."""

from __future__ import annotations

import logging
from typing import Literal

import numpy as np

from sssbathy.options import option
from sssbathy.products import Soundings
from sssbathy.sparse.base import SparseOptions, SparseSourceBase, nadir_soundings
from sssbathy.sparse.nadir import NadirOptions, NadirSource
from sssbathy.swath import Swath

log = logging.getLogger(__name__)


class AltimeterOptions(SparseOptions):
    sigma_m: float = option(0.1, description="one-sigma uncertainty of an altimeter sounding", unit="m", gt=0)
    min_altitude_m: float = option(0.2, description="altitudes below this are treated as dropouts", unit="m", ge=0)
    max_altitude_m: float = option(500.0, description="altitudes above this are treated as dropouts", unit="m", gt=0)
    without_altimeter: Literal["none", "bottom-track"] = option(
        "none",
        description="what a line without any altimeter sounding gets (none recorded, or all dropouts): 'none', "
        "or 'bottom-track' (its nadir depth from sparse.nadir's default path tracker)",
    )
    beam_edge_depression_deg: float = option(
        90.0, description="with without_altimeter: bottom-track, the sonar's first-echo angle (see sparse.nadir)",
        unit="deg", gt=10, le=90,
    )


class AltimeterSource(SparseSourceBase):
    """Soundings at nadir from the recorded sensor depth plus altitude (one per ping with an altitude).

    Dropouts (missing, or outside ``min_altitude_m``-``max_altitude_m``) give no sounding. With
    ``without_altimeter: bottom-track`` a line that ends up with no sounding at all is bottom-tracked
    instead (the soundings are marked ``sparse.nadir``), so that a survey whose altimeter failed on
    some lines still has a nadir depth on every line.
    """

    name = "sparse.altimeter"
    Options = AltimeterOptions
    options: AltimeterOptions

    def measure(self, swath: Swath) -> Soundings:
        altitude = swath.altitude_m
        with np.errstate(invalid="ignore"):
            good = np.isfinite(altitude) & (altitude >= self.options.min_altitude_m) & (altitude <= self.options.max_altitude_m)
        return nadir_soundings(swath, np.where(good, altitude, np.nan), np.full(swath.n_pings, self.options.sigma_m), self.name)

    def soundings(self, swath: Swath) -> Soundings:
        """The altimeter's soundings, or, for a line left with none and ``without_altimeter:
        bottom-track``, the bottom track's."""
        soundings = self.measure(swath)
        if soundings.count > 0 or self.options.without_altimeter == "none":
            return soundings
        # sparse.nadir with its defaults, so the two stages track the bottom the same way.
        tracked = NadirSource(NadirOptions(beam_edge_depression_deg=self.options.beam_edge_depression_deg), self.context).measure(swath)
        log.info("%s: %s: no altimeter sounding; nadir depth from the bottom track in %d of %d pings",
                 self.name, swath.source, tracked.count, swath.n_pings)
        return tracked
