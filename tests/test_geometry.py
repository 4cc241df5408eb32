"""Pixel placement against hand-computed cases: flat seabed, known altitude, headings 0/90/180 deg."""

from __future__ import annotations

import numpy as np
import pytest

from sssbathy.geometry import ground_offsets, place, slant_ranges
from sssbathy.products import DepthEstimate
from tests.helpers import flat_swath


def _flat_estimate(swath, depth: float) -> DepthEstimate:
    d = np.full(swath.port.shape, depth, dtype=np.float32)
    s = np.full(swath.port.shape, 0.1, dtype=np.float32)
    return DepthEstimate(d, d.copy(), s, s.copy())


def test_slant_range_of_samples() -> None:
    swath = flat_swath(samples=100, slant_range_m=50.0)
    r = slant_ranges(swath)
    assert r[0, 0] == pytest.approx(0.25) and r[0, -1] == pytest.approx(49.75)


@pytest.mark.parametrize(
    "heading, starboard_dir",
    [(0.0, (1.0, 0.0)), (90.0, (0.0, -1.0)), (180.0, (-1.0, 0.0)), (270.0, (0.0, 1.0))],
)
def test_heading_rotates_starboard(heading: float, starboard_dir: tuple[float, float]) -> None:
    swath = flat_swath(pings=1, samples=400, slant_range_m=40.0, altitude_m=10.0, sensor_depth_m=5.0, heading_deg=heading)
    along, across, valid = ground_offsets(swath, np.full(swath.port.shape, 15.0))
    i = 199  # r_s = 19.95 m
    r_s = (i + 0.5) * 0.1
    assert valid[0, i]
    assert across[0, i] == pytest.approx(np.sqrt(r_s**2 - 10.0**2), abs=1e-9)
    est = _flat_estimate(swath, 15.0)
    est.port_depth_m[:] = np.nan  # starboard only
    pts = place(swath, est)
    k = np.argmin(np.abs(np.hypot(pts.x - swath.x[0], pts.y - swath.y[0]) - np.sqrt(r_s**2 - 100)))
    dx, dy = pts.x[k] - swath.x[0], pts.y[k] - swath.y[0]
    assert dx == pytest.approx(starboard_dir[0] * np.sqrt(r_s**2 - 100), abs=1e-6)
    assert dy == pytest.approx(starboard_dir[1] * np.sqrt(r_s**2 - 100), abs=1e-6)


def test_port_is_opposite_starboard() -> None:
    swath = flat_swath(pings=1, heading_deg=0.0)
    pts = place(swath, _flat_estimate(swath, 15.0))
    east = pts.x - swath.x[0]
    n = pts.count // 2
    np.testing.assert_allclose(east[:n], -east[n:][::1], atol=1e-9)
    assert (east[:n] < 0).all() and (east[n:] > 0).all()


def test_water_column_not_placed() -> None:
    swath = flat_swath(pings=1, samples=400, slant_range_m=40.0, altitude_m=10.0)
    _, _, valid = ground_offsets(swath, np.full(swath.port.shape, 15.0))
    r = slant_ranges(swath)[0]
    np.testing.assert_array_equal(valid[0], r > 10.0)


def test_pitch_shifts_points_forward_by_dz_tan_pitch() -> None:
    swath = flat_swath(pings=1, samples=400, slant_range_m=40.0, altitude_m=10.0, pitch_deg=10.0)
    along, across, valid = ground_offsets(swath, np.full(swath.port.shape, 15.0))
    i = 300
    r_s = (i + 0.5) * 0.1
    theta = np.radians(10.0)
    assert along[0, i] == pytest.approx(10.0 * np.tan(theta))
    assert across[0, i] == pytest.approx(np.sqrt(r_s**2 - (10.0 / np.cos(theta)) ** 2))
    # The point is r_s from the sonar in 3-D.
    assert np.sqrt(along[0, i] ** 2 + across[0, i] ** 2 + 10.0**2) == pytest.approx(r_s)
