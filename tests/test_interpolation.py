"""Along-track gap bridging of the sparse depths (the interpolation over a side is tested with
the estimator that uses it, tests/estimators/test_sparse_interp.py)."""

from __future__ import annotations

import numpy as np

from sssbathy.interpolation import bridge_gaps


def test_gaps_bridged_or_left() -> None:
    values = np.array([1.0, np.nan, 3.0, np.nan, np.nan, np.nan, 7.0, np.nan])
    np.testing.assert_allclose(bridge_gaps(values, 1), [1, 2, 3, np.nan, np.nan, np.nan, 7, np.nan])
    np.testing.assert_allclose(bridge_gaps(values, 3), [1, 2, 3, 4, 5, 6, 7, np.nan])


def test_nothing_to_bridge_from() -> None:
    np.testing.assert_array_equal(bridge_gaps(np.array([np.nan, 2.0, np.nan]), 10), [np.nan, 2.0, np.nan])
    np.testing.assert_array_equal(bridge_gaps(np.array([1.0, np.nan, 3.0]), 0), [1.0, np.nan, 3.0])
