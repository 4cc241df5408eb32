"""The network's input channels: scaling by the slant range, and the distance channel."""

from __future__ import annotations

import numpy as np

from sssbathy.nn.inputs import IN_CHANNELS, no_prior, window_inputs


def test_channels_are_per_slant_range_and_distance_is_clipped() -> None:
    pings, bins = 3, 8
    intensity = np.zeros((pings, bins))
    sparse = np.zeros((pings, bins))
    sparse[1, 2] = 12.0
    prior = np.full((pings, bins), 10.0)
    distance = np.array([[0.0, 15.0, 30.0, 60.0, 120.0, np.inf, np.nan, 3.0]] * pings)
    slant = np.array([30.0, 60.0, 30.0])
    x = window_inputs(intensity, sparse, prior, distance, slant)
    assert x.shape == (IN_CHANNELS, pings, bins) and x.dtype == np.float32
    assert x[1, 1, 2] == np.float32(12.0 / 60.0)
    np.testing.assert_allclose(x[2, :, 0], 10.0 / slant, rtol=1e-6)
    np.testing.assert_allclose(x[3, 0], (np.arange(bins) + 0.5) / bins, rtol=1e-6)
    # distance / slant range, clipped to 1; unknown (inf or NaN) counts as far
    np.testing.assert_allclose(x[4, 0], [0, 0.5, 1, 1, 1, 1, 1, 0.1], rtol=1e-6)
    np.testing.assert_allclose(x[4, 1], [0, 0.25, 0.5, 1, 1, 1, 1, 0.05], rtol=1e-6)


def test_no_prior_means_nothing_known() -> None:
    prior, distance = no_prior((2, 4))
    x = window_inputs(np.zeros((2, 4)), np.zeros((2, 4)), prior, distance, 50.0)
    assert (x[2] == 0).all() and (x[4] == 1).all()
