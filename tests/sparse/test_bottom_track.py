"""How bottom_track combines the two sides' first returns."""

from __future__ import annotations

import numpy as np

from sssbathy.sparse.bottom_track import combined_sides


def test_agreeing_sides_give_their_mean() -> None:
    port, starboard = np.full(100, 4.0), np.full(100, 4.1)
    np.testing.assert_allclose(combined_sides(port, starboard, np.full(100, 0.03), 15), 4.05)


def test_a_side_astray_between_gaps_gives_way_to_the_one_near_the_agreeing_pings() -> None:
    # Starboard is untracked around pings 40-60 but for a short excursion to 1.1-2.5 m (into a
    # surface band); port follows the seabed at 4.0 m throughout. The mean there was 1.4 m too shallow.
    pings = 120
    port = np.full(pings, 4.0)
    starboard = np.full(pings, 4.02)
    starboard[35:65] = np.nan
    starboard[45:57] = np.linspace(1.1, 2.5, 12)
    combined = combined_sides(port, starboard, np.full(pings, 0.03), 15)
    np.testing.assert_allclose(combined[45:57], 4.0)
    np.testing.assert_allclose(combined[:35], 4.01)
    np.testing.assert_allclose(combined[35:45], 4.0)  # one side: that side


def test_sides_that_never_agree_keep_the_mean() -> None:
    # Nothing to tell which side is astray: the mean, as before.
    port, starboard = np.full(60, 4.0), np.full(60, 5.0)
    np.testing.assert_allclose(combined_sides(port, starboard, np.full(60, 0.03), 15), 4.5)


def test_a_side_astray_to_the_end_of_the_line_gives_way_to_the_one_that_agreed_before() -> None:
    # The line's last 24 pings: starboard takes a surface band at 0.8-1.2 m (after a few pings of
    # no pick), port stays on the seabed at 5.8 m. No ping within the running median's reach
    # agrees there, so the median of the agreeing pings before the gap stands in for it (measured
    # on benchmarks/surface_echo.py, seed 25, 1 m / 5.9 m: the mean of the sides, 2.5 m short).
    pings = 200
    port = np.full(pings, 5.8)
    starboard = np.full(pings, 5.8)
    starboard[150:176] = np.nan
    starboard[176:] = np.linspace(0.8, 1.2, 24)
    combined = combined_sides(port, starboard, np.full(pings, 0.03), 15)
    np.testing.assert_allclose(combined[176:], 5.8)


def test_a_side_astray_far_beyond_the_agreeing_pings_keeps_the_mean() -> None:
    # The nearest agreeing pings 100 pings away (beyond 3 x median_pings) are too far to say
    # which side is astray: the mean.
    pings = 200
    port = np.full(pings, 5.8)
    starboard = np.full(pings, 5.8)
    starboard[20:100] = np.nan
    starboard[100:] = 1.0
    combined = combined_sides(port, starboard, np.full(pings, 0.03), 15)
    np.testing.assert_allclose(combined[150:], 3.4)
