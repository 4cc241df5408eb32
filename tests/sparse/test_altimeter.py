"""sparse.altimeter: one sounding per ping with a valid altitude, at sensor depth + altitude."""

from __future__ import annotations

import numpy as np

from sssbathy.sparse.altimeter import AltimeterOptions, AltimeterSource
from sssbathy.stages.base import RunContext
from tests.helpers import flat_swath


def test_soundings_at_nadir_with_dropouts() -> None:
    swath = flat_swath(pings=10, altitude_m=8.0, sensor_depth_m=3.0)
    swath.altitude_m[[2, 5]] = [np.nan, 0.05]  # dropout and a below-minimum reading
    source = AltimeterSource(AltimeterOptions(sigma_m=0.2), RunContext(crs=swath.crs, resolution_m=1.0))
    s = source.soundings(swath)
    assert s.count == 8
    np.testing.assert_array_equal(s.ping, [0, 1, 3, 4, 6, 7, 8, 9])
    np.testing.assert_allclose(s.depth_m, 11.0)
    np.testing.assert_allclose(s.sigma_m, 0.2)
    np.testing.assert_allclose(s.x, swath.x[s.ping])
    assert np.isnan(s.nadir_depth_m[[2, 5]]).all() and s.nadir_depth_m[0] == 11.0
    assert s.source == "sparse.altimeter"
