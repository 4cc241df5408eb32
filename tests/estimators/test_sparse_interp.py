"""estimators.sparse_interp: the sparse depths interpolated, anchored on each ping's own nadir depth."""

from __future__ import annotations

import numpy as np
import pytest

from sssbathy.association import associate, concat_soundings
from sssbathy.errors import DataError
from sssbathy.estimators.sparse_interp import SparseInterpEstimator, SparseInterpOptions
from sssbathy.interpolation import sparse_surface
from sssbathy.geometry import slant_ranges
from sssbathy.products import SparseDepth
from sssbathy.sparse.altimeter import AltimeterOptions, AltimeterSource
from sssbathy.stages.base import RunContext
from tests.helpers import flat_swath

NEIGHBOUR_M = 12.0  # the other line's offset to starboard
BOULDER = slice(200, 211)  # pings over a 1 m boulder under the track (2.5 m of line)


def _line_and_neighbour(pings: int = 400, undulation_m: float = 0.0, boulder_m: float = 1.0) -> tuple:
    """A line heading north over a seabed level across track, 10 m below the sonar, optionally
    undulating along track (``undulation_m`` over 40 m), with a boulder under the track at
    :data:`BOULDER`; plus the soundings of a parallel line 12 m to starboard (no boulder there)."""
    swath = flat_swath(pings=pings, samples=400, slant_range_m=40.0, altitude_m=10.0, sensor_depth_m=5.0)
    along = swath.y - swath.y[0]
    swath.altitude_m[:] = 10.0 + undulation_m * np.sin(2 * np.pi * along / 40.0)
    ctx = RunContext(crs=swath.crs)
    neighbour = AltimeterSource(AltimeterOptions(), ctx).soundings(swath)
    neighbour.x = neighbour.x + NEIGHBOUR_M  # same seabed depth at the same northing
    swath.altitude_m[BOULDER] -= boulder_m
    own = AltimeterSource(AltimeterOptions(), ctx).soundings(swath)
    image = associate(swath, concat_soundings([own, neighbour]))
    return swath, SparseDepth(own, image), ctx


def test_every_first_return_gets_its_own_nadir_depth() -> None:
    swath, sparse, _ = _line_and_neighbour(undulation_m=3.0)
    first_return = swath.altitude_m[:, None] + 1e-3
    for side in ("port", "starboard"):
        dz, distance = sparse_surface(swath, sparse, side, first_return)
        np.testing.assert_allclose(dz[:, 0], swath.altitude_m, atol=1e-3)
        assert distance.max() < 1e-2


def test_a_boulder_under_the_track_fades_and_its_neighbours_keep_their_depth() -> None:
    swath, sparse, _ = _line_and_neighbour()
    r_s = slant_ranges(swath)
    h = swath.altitude_m[:, None]
    dz, _ = sparse_surface(swath, sparse, "starboard", r_s)
    seabed = r_s > h
    rows = np.arange(swath.n_pings)[:, None]
    on_boulder = (rows >= BOULDER.start) & (rows < BOULDER.stop)
    # Away from the boulder the seabed is at 10 m everywhere, boulder pings included once past it.
    # (Up to 0.04 m: what is left of the boulder's relief at the neighbour's soundings, exp(-6.6 / 2)
    # of it, spreads to the pings beside it.)
    off = seabed & ~on_boulder & (rows > 20) & (rows < swath.n_pings - 20)
    assert np.abs(dz - 10.0)[off].max() < 0.04
    far = seabed & on_boulder & (r_s - h > 5 * 2.0)  # five decay lengths past the first return
    assert np.abs(dz - 10.0)[far].max() < 0.04  # as above
    beside = seabed & (np.abs(rows - 205) > 5) & (np.abs(rows - 205) < 30) & (r_s < h + 1.0)
    assert np.abs(dz - 10.0)[beside].max() < 0.04


def test_line_with_nothing_associated_is_flat_away_from_local_relief() -> None:
    swath, sparse, ctx = _line_and_neighbour(pings=100, boulder_m=0.0)
    own_only = SparseDepth(sparse.soundings, associate(swath, sparse.soundings))
    est = SparseInterpEstimator(SparseInterpOptions(), ctx).estimate(swath, own_only)
    valid = np.isfinite(est.port_depth_m)
    assert valid.mean() > 0.5
    np.testing.assert_allclose(est.port_depth_m[valid], 15.0, atol=1e-5)


def test_sigma_grows_with_the_distance_to_a_sounding() -> None:
    swath, sparse, ctx = _line_and_neighbour(pings=50)
    est = SparseInterpEstimator(SparseInterpOptions(sounding_sigma_m=0.1, sigma_per_m=0.05), ctx).estimate(swath, sparse)
    row = est.port_sigma_m[25]
    finite = row[np.isfinite(row)]
    assert finite[0] == pytest.approx(0.1, abs=0.01) and np.all(np.diff(finite) >= -1e-6) and finite[-1] > 1.0


def test_no_sparse_depth_is_an_error() -> None:
    swath, sparse, _ = _line_and_neighbour(pings=20)
    swath.altitude_m[:] = np.nan
    ctx = RunContext(crs=swath.crs)
    empty = AltimeterSource(AltimeterOptions(), ctx).soundings(swath)
    with pytest.raises(DataError, match="no sparse depth to interpolate"):
        sparse_surface(swath, SparseDepth(empty, associate(swath, empty)), "port", slant_ranges(swath))
