"""estimators.sparse_interp: the sparse depths interpolated, anchored on each ping's own nadir depth."""

from __future__ import annotations

import numpy as np
import pytest

from sssbathy.association import associate, concat_soundings
from sssbathy.errors import DataError
from sssbathy.estimators.sparse_interp import SparseInterpEstimator, SparseInterpOptions, sparse_surface
from sssbathy.geometry import slant_ranges
from sssbathy.products import SparseDepth
from sssbathy.sparse.altimeter import AltimeterOptions, AltimeterSource
from sssbathy.stages.base import RunContext
from tests.helpers import flat_swath

NEIGHBOUR_M = 12.0  # the other line's offset to starboard


def _undulating_along_track(pings: int = 400) -> tuple:
    """A line heading north over a seabed that is level across track and undulates along track (3 m over
    40 m), with a 1 m ridge across the track every tenth ping (what boulders and roughness do to the
    nadir depths), plus the soundings of a parallel line 12 m to starboard over the same seabed."""
    swath = flat_swath(pings=pings, samples=400, slant_range_m=40.0, altitude_m=10.0, sensor_depth_m=5.0)
    along = swath.y - swath.y[0]
    ridges = np.where(np.arange(pings) % 10 == 0, 1.0, 0.0)
    swath.altitude_m[:] = 10.0 + 3.0 * np.sin(2 * np.pi * along / 40.0) - ridges
    ctx = RunContext(crs=swath.crs, resolution_m=1.0)
    own = AltimeterSource(AltimeterOptions(), ctx).soundings(swath)
    neighbour = AltimeterSource(AltimeterOptions(), ctx).soundings(swath)
    neighbour.x = neighbour.x + NEIGHBOUR_M  # same seabed depth at the same northing
    image = associate(swath, concat_soundings([own, neighbour]))
    return swath, SparseDepth(own, image), ctx


def test_level_seabed_across_track_is_exact_when_anchored() -> None:
    swath, sparse, _ = _undulating_along_track()
    r_s = slant_ranges(swath)
    h = swath.altitude_m[:, None]
    # Between the first return and the neighbour's soundings, away from the line's ends.
    between = (r_s > h) & (r_s < np.sqrt(NEIGHBOUR_M**2 + h**2)) & (np.arange(swath.n_pings)[:, None] > 20) \
        & (np.arange(swath.n_pings)[:, None] < swath.n_pings - 20)
    assert sparse.image.starboard_mask.sum() > 100
    dz, _ = sparse_surface(swath, sparse, "starboard", r_s, anchored=True)
    truth = np.broadcast_to(h, r_s.shape)
    assert np.abs(dz - truth)[between].max() < 1e-6
    # The older interpolation over slant range is not: next to the track it mixes in the first
    # returns of neighbouring pings (a ridge's, or those either side of a ridge), which lie at
    # other slant ranges (why the anchoring exists).
    old, _ = sparse_surface(swath, sparse, "starboard", r_s, anchored=False)
    near = between & (r_s < h + 1.0)
    assert np.abs(old - truth)[near].mean() > 0.05


def test_line_with_nothing_associated_is_flat_per_ping() -> None:
    swath, sparse, ctx = _undulating_along_track(pings=50)
    own_only = SparseDepth(sparse.soundings, associate(swath, sparse.soundings))
    est = SparseInterpEstimator(SparseInterpOptions(), ctx).estimate(swath, own_only)
    expected = np.broadcast_to((swath.sensor_depth_m + swath.altitude_m)[:, None], est.port_depth_m.shape)
    valid = np.isfinite(est.port_depth_m)
    assert valid.mean() > 0.5
    np.testing.assert_allclose(est.port_depth_m[valid], expected[valid], atol=1e-5)


def test_sigma_grows_with_the_distance_to_a_sounding() -> None:
    swath, sparse, ctx = _undulating_along_track(pings=50)
    est = SparseInterpEstimator(SparseInterpOptions(sounding_sigma_m=0.1, sigma_per_m=0.05), ctx).estimate(swath, sparse)
    row = est.port_sigma_m[25]
    finite = row[np.isfinite(row)]
    assert finite[0] == pytest.approx(0.1, abs=0.01) and np.all(np.diff(finite) >= -1e-6) and finite[-1] > 1.0


def test_no_sparse_depth_is_an_error() -> None:
    swath, sparse, _ = _undulating_along_track(pings=20)
    swath.altitude_m[:] = np.nan
    ctx = RunContext(crs=swath.crs, resolution_m=1.0)
    empty = AltimeterSource(AltimeterOptions(), ctx).soundings(swath)
    with pytest.raises(DataError, match="no sparse depth to interpolate"):
        sparse_surface(swath, SparseDepth(empty, associate(swath, empty)), "port", slant_ranges(swath))
