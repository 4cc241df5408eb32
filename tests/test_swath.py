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


def test_pings_with_unphysical_values_are_dropped_and_counted() -> None:
    from pathlib import Path

    from sssbathy.swath import drop_unusable_pings

    swath = flat_swath(pings=20)
    swath.pitch_deg[3] = -5.2e6  # a corrupt field that still parses (found by the fuzzer)
    swath.roll_deg[4] = 400.0
    swath.sound_speed_mps[5] = 0.0
    swath.sensor_depth_m[6] = np.nan
    swath.altitude_m[7] = 1e30  # not a ping to drop: no altitude
    kept = drop_unusable_pings(swath, Path("line.npz"))
    assert kept.n_pings == 16
    assert kept.dropped_pings == {"sensor_depth_m not finite": 1, "pitch_deg beyond +-90 deg": 1, "roll_deg beyond +-90 deg": 1,
                                  "sound_speed_mps outside 1,300-1,800 m/s": 1}
    assert np.isnan(kept.altitude_m[3]) and np.isfinite(kept.altitude_m[[0, 1, 2, 4]]).all()


def test_a_ping_whose_position_jumps_off_the_track_is_dropped() -> None:
    from pathlib import Path

    from sssbathy.swath import drop_position_jumps

    swath = flat_swath(pings=40, speed_mps=2.0, ping_rate_hz=4.0)  # 0.5 m per ping
    swath.x[10] += 61_000.0  # one corrupt longitude: 61 km off
    swath.y[11] += 80.0  # 80 m off: within the 150 m allowed (50 m, plus 50 m/s over the 2 s of 9 pings), kept
    kept = drop_position_jumps(swath, Path("line.npz"))
    assert kept.n_pings == 39 and kept.dropped_pings == {"position jumping away from the track": 1}
    assert kept.x.max() - kept.x.min() < 1.0
    # A real line turning or speeding up is not a jump.
    turning = flat_swath(pings=40, speed_mps=10.0)
    turning.x[20:] += np.arange(20) * 5.0
    assert drop_position_jumps(turning, Path("line.npz")).n_pings == 40
