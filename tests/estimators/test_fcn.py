"""``estimators.fcn``'s pure helpers; the network paths are tested in tests/nn (they need a trained model)."""

from __future__ import annotations

import numpy as np
import pytest

from sssbathy.estimators.fcn import combine_estimates
from sssbathy.products import DepthEstimate


def test_combine_estimates_is_the_inverse_variance_mixture() -> None:
    def one(depth: list[float], sigma: list[float]) -> DepthEstimate:
        d, s = np.array([depth], np.float32), np.array([sigma], np.float32)
        return DepthEstimate(d, d.copy(), s, s.copy())

    nan = float("nan")
    out = combine_estimates(one([10.0, nan, 5.0, nan], [1.0, nan, 0.5, nan]), one([12.0, 7.0, nan, nan], [2.0, 0.3, nan, nan]))
    # weights 1 and 1/4: mean 0.8 * 10 + 0.2 * 12; variance 0.8 * (1 + 100) + 0.2 * (4 + 144) - 10.4^2 = 2.24
    np.testing.assert_allclose(out.port_depth_m[0, :3], [10.4, 7.0, 5.0], atol=1e-5)
    np.testing.assert_allclose(out.port_sigma_m[0, :3], [np.sqrt(2.24), 0.3, 0.5], atol=1e-5)
    assert np.isnan(out.port_depth_m[0, 3]) and np.isnan(out.starboard_sigma_m[0, 3])


@pytest.mark.parametrize("zero_sparse, own, other, without_own_nadir, fallback, plan", [
    (True, True, True, "both", "builtin-sidescan-only", "main, sparse zeroed"),  # weights trained without it: zeroed, whatever there is
    (False, True, True, "both", "builtin-sidescan-only", "main"),  # the line's own nadir depth: what the main weights know
    (False, True, False, "sidescan-only", "none", "main"),
    (False, False, True, "main", "builtin-sidescan-only", "main"),  # other lines' soundings, asked for the main weights
    (False, False, True, "both", "none", "main"),  # no fallback weights to combine with
    (False, False, True, "both", "builtin-sidescan-only", "both"),  # the default for such a line
    (False, False, True, "sidescan-only", "builtin-sidescan-only", "fallback"),
    (False, False, False, "both", "builtin-sidescan-only", "fallback"),  # no sparse depth at all
    (False, False, False, "main", "builtin-sidescan-only", "fallback"),
    (False, False, False, "both", "none", "none"),  # ... and no fallback: no estimate
])
def test_the_weights_chosen_for_a_line(zero_sparse, own, other, without_own_nadir, fallback, plan) -> None:
    from sssbathy.estimators.fcn import choose_weights

    assert choose_weights(zero_sparse=zero_sparse, has_own_nadir=own, has_other=other,
                          without_own_nadir=without_own_nadir, fallback=fallback) == plan
