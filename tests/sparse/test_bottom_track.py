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
