"""Along-track gap bridging of the sparse depths (the interpolation over a side is tested with
the estimator that uses it, tests/estimators/test_sparse_interp.py)."""

from __future__ import annotations

import numpy as np

from sssbathy.interpolation import bridge_gaps, bridging_departure_m, offsets_beside_gaps, within_reach


def test_gaps_bridged_or_left() -> None:
    values = np.array([1.0, np.nan, 3.0, np.nan, np.nan, np.nan, 7.0, np.nan])
    np.testing.assert_allclose(bridge_gaps(values, 1), [1, 2, 3, np.nan, np.nan, np.nan, 7, np.nan])
    np.testing.assert_allclose(bridge_gaps(values, 3), [1, 2, 3, 4, 5, 6, 7, np.nan])


def test_nothing_to_bridge_from() -> None:
    np.testing.assert_array_equal(bridge_gaps(np.array([np.nan, 2.0, np.nan]), 10), [np.nan, 2.0, np.nan])
    np.testing.assert_array_equal(bridge_gaps(np.array([1.0, np.nan, 3.0]), 0), [1.0, np.nan, 3.0])


def _sine(samples: int, period: float, amplitude: float) -> np.ndarray:
    return amplitude * np.sin(2 * np.pi * np.arange(samples) / period)


def test_a_bridge_is_as_uncertain_as_the_same_bridge_elsewhere_on_the_line() -> None:
    # A seabed swell of 0.2 m amplitude and 100 pings' period, 30 pings missing: over many periods
    # the RMS departure of a sine from its chord of span s at d into it is
    # a / sqrt(2) * |exp(i w d) - (s - d) / s - d / s * exp(i w s)|.
    amplitude, period = 0.2, 100.0
    measured = _sine(4000, period, amplitude)
    measured[2000:2030] = np.nan
    filled = bridge_gaps(measured, 50)
    departure = bridging_departure_m(measured, filled)
    w, span = 2 * np.pi / period, 31
    for d in (1, 10, 15, 25):
        chord = (span - d) / span + d / span * np.exp(1j * w * span)
        expected = amplitude / np.sqrt(2) * abs(np.exp(1j * w * d) - chord)
        assert abs(departure[1999 + d] - expected) <= 0.02 * expected
    assert np.all(departure[np.isfinite(measured)] == 0.0)
    # Longer into the gap, more uncertain, up to its middle.
    assert departure[2000] < departure[2007] < departure[2014]


def test_a_held_end_is_as_uncertain_as_the_line_changes_over_as_many_samples() -> None:
    amplitude, period = 0.2, 100.0
    measured = _sine(3000, period, amplitude)
    measured[-20:] = np.nan
    filled = np.where(np.isfinite(measured), measured, measured[-21])
    departure = bridging_departure_m(measured, filled)
    w = 2 * np.pi / period
    for d in (1, 5, 20):
        expected = amplitude / np.sqrt(2) * abs(np.exp(1j * w * d) - 1)
        assert abs(departure[2979 + d] - expected) <= 0.02 * expected


def test_a_bridge_carries_its_ends_offsets_from_the_line_around_them() -> None:
    # A flat seabed whose two picks next to the gap lie 0.3 m short (a band's edge): the bridge
    # between them is 0.3 m off, and says so where the ends are judged against the line around.
    measured = np.zeros(1000)
    measured[500:540] = np.nan
    measured[499] = measured[540] = -0.3
    filled = bridge_gaps(measured, 50)
    without = bridging_departure_m(measured, filled)
    with_ends = bridging_departure_m(measured, filled, offsets_beside_gaps(measured, 151, 50))
    gap = slice(500, 540)
    assert np.all(without[gap] < 0.05)
    np.testing.assert_allclose(with_ends[gap], 0.3, atol=0.05)
    assert np.all(with_ends[np.isfinite(measured)] == 0.0)


def test_too_few_stretches_of_a_bridges_shape_give_the_values_spread() -> None:
    measured = np.array([0.0, 1.0, np.nan, np.nan, 0.0, 1.0])
    filled = bridge_gaps(measured, 5)
    departure = bridging_departure_m(measured, filled)
    np.testing.assert_allclose(departure[2:4], np.std([0.0, 1.0, 0.0, 1.0]))
    assert np.all(np.isnan(bridging_departure_m(measured, measured)[2:4]))


def test_picks_beside_a_gap_are_as_uncertain_as_they_lie_off_the_line() -> None:
    # A flat seabed whose last five picks before a gap lie 0.3 m short, and picks 0.3 m short 50
    # and 51 samples after it and far from it: those within the reach (50) of the gap count, the
    # others are the tracker's scatter, which the sigma has otherwise.
    measured = np.zeros(1000)
    measured[500:510] = np.nan
    measured[495:500] = measured[559] = measured[560] = measured[800] = -0.3
    offsets = offsets_beside_gaps(measured, 151, 50)
    np.testing.assert_allclose(offsets[[495, 496, 497, 498, 499, 559]], 0.3, atol=1e-9)
    assert np.all(np.isnan(offsets[500:510]))
    assert offsets[560] == 0.0 and offsets[800] == 0.0
    assert np.count_nonzero(offsets[np.isfinite(offsets)]) == 6


def test_within_reach_of_a_marked_sample() -> None:
    mask = np.zeros(12, dtype=bool)
    mask[[3, 10]] = True
    np.testing.assert_array_equal(np.flatnonzero(within_reach(mask, 2)), [1, 2, 3, 4, 5, 8, 9, 10, 11])
    assert not within_reach(np.zeros(5, dtype=bool), 3).any()
    assert within_reach(np.array([True]), 50).all()  # a reach longer than the series
