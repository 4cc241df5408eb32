"""estimators.flat: depth at the nadir depth, sigma growing with ground range, gap bridging."""

from __future__ import annotations

import numpy as np
import pytest

from sssbathy.errors import DataError
from sssbathy.estimators.flat import FlatEstimator, FlatOptions
from sssbathy.sparse.altimeter import AltimeterOptions, AltimeterSource
from sssbathy.sparse.base import SparseOptions
from sssbathy.sparse.none import NoSparseSource
from sssbathy.association import associate
from sssbathy.products import SparseDepth
from sssbathy.stages.base import RunContext
from tests.helpers import flat_swath


def _run(swath, **options):
    ctx = RunContext(crs=swath.crs)
    soundings = AltimeterSource(AltimeterOptions(), ctx).soundings(swath)
    return FlatEstimator(FlatOptions(**options), ctx).estimate(swath, SparseDepth(soundings, associate(swath, soundings)))


def test_depth_and_sigma() -> None:
    swath = flat_swath(pings=5, samples=400, slant_range_m=40.0, altitude_m=10.0, sensor_depth_m=5.0)
    est = _run(swath, nadir_sigma_m=0.1, slope_prior_deg=2.0)
    np.testing.assert_allclose(est.port_depth_m, 15.0)
    r_s = 30.05  # sample 300
    ground = np.sqrt(r_s**2 - 100.0)
    assert est.starboard_sigma_m[0, 300] == pytest.approx(np.hypot(0.1, ground * np.tan(np.radians(2.0))), rel=1e-5)
    assert est.starboard_sigma_m[0, 399] > est.starboard_sigma_m[0, 200] > est.starboard_sigma_m[0, 100]


def test_no_nadir_depth_is_an_error() -> None:
    swath = flat_swath(pings=5)
    swath.altitude_m[:] = np.nan
    with pytest.raises(DataError, match="no nadir depth for any ping from sparse.altimeter"):
        _run(swath)


def test_line_without_own_soundings_uses_associated_ones() -> None:
    swath = flat_swath(pings=20, samples=400, slant_range_m=40.0, altitude_m=10.0, sensor_depth_m=5.0)
    ctx = RunContext(crs=swath.crs)
    own = AltimeterSource(AltimeterOptions(), ctx).soundings(swath)
    crossing = AltimeterSource(AltimeterOptions(), ctx).soundings(swath)  # stands in for another line's soundings
    crossing.x = crossing.x + 12.0  # 12 m to starboard: seen mid-swath by this line
    image = associate(swath, crossing)
    none = NoSparseSource(SparseOptions(), ctx).soundings(swath)  # the line's own altimeter recorded nothing
    est = FlatEstimator(FlatOptions(), ctx).estimate(swath, SparseDepth(none, image))
    assert image.count > 0 and own.count == 20
    np.testing.assert_allclose(est.starboard_depth_m[np.isfinite(est.starboard_depth_m)], 15.0, atol=1e-4)
