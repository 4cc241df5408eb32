"""The canonical swath: shape checks, subsetting, CRS conversion and held-position interpolation."""

from __future__ import annotations

import numpy as np
import pytest

from sssbathy.swath import interpolate_held_positions
from tests.helpers import flat_swath


def test_shape_checks() -> None:
    swath = flat_swath(pings=10)
    with pytest.raises(ValueError, match="heading_deg has shape"):
        type(swath)(**{**swath.__dict__, "heading_deg": np.zeros(3)})


def test_subset_keeps_fields_in_step() -> None:
    swath = flat_swath(pings=10)
    sub = swath.subset(np.arange(10) % 2 == 0)
    assert sub.n_pings == 5
    np.testing.assert_array_equal(sub.time_s, swath.time_s[::2])
    np.testing.assert_array_equal(sub.port, swath.port[::2])


def test_held_positions_interpolated_in_time() -> None:
    t = np.arange(7, dtype=float)
    x = np.array([0, 0, 0, 3, 3, 3, 3], dtype=float)  # fixes at t=0 and t=3, held afterwards
    y = np.zeros(7)
    xi, yi, changed = interpolate_held_positions(t, x, y)
    np.testing.assert_allclose(xi, [0, 1, 2, 3, 3, 3, 3])
    assert changed == 2


def test_to_crs_round_trip() -> None:
    swath = flat_swath(pings=5, heading_deg=30.0)
    back = swath.to_crs("EPSG:4326").to_crs(swath.crs)
    np.testing.assert_allclose(back.x, swath.x, atol=1e-6)
    # convergence is taken by finite differences: 1e-4 deg is 0.1 mm at 50 m range
    np.testing.assert_allclose(back.heading_deg, swath.heading_deg, atol=1e-4)
