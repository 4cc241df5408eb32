"""Intensity normalisation: sonar-specific factors cancel; the real recording looks like the simulated ones."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sssbathy.intensity import (CLIP, centred_windows, downsample_bins, downsample_mean_valid, normalize, prefix_sums,
                                running_statistic, true_runs)
from sssbathy.formats import read_swath
from tests.helpers import flat_swath


def test_range_only_gain_cancels() -> None:
    rng = np.random.default_rng(0)
    image = rng.gamma(2.0, 500.0, size=(300, 256))
    gain = np.exp(np.linspace(0, 4, 256))[None, :] * 7.0  # a TVG-like gain and a constant
    np.testing.assert_allclose(normalize(image), normalize(image * gain), atol=1e-4)
    eight_bit = np.clip(image / 64, 1, 255).astype(np.uint8)  # another bit depth
    a, b = normalize(image), normalize(eight_bit.astype(float) * 64)
    assert np.corrcoef(a.ravel(), b.ravel())[0, 1] > 0.95


def test_downsampling() -> None:
    image = np.arange(12, dtype=float).reshape(1, 12)
    np.testing.assert_allclose(downsample_bins(image, 4), [[1, 4, 7, 10]])
    values = np.array([[1.0, 3.0, 5.0, 100.0]])
    valid = np.array([[True, True, True, False]])
    mean, ok = downsample_mean_valid(values, valid, 2)
    np.testing.assert_allclose(mean, [[2.0, 5.0]])
    np.testing.assert_array_equal(ok, [[True, True]])  # half of the second block is valid


def test_real_recording_normalises_like_simulated_data(scotsman_xtf: Path) -> None:
    real = read_swath(scotsman_xtf)
    sim = flat_swath(pings=400, samples=1024)
    for swath in (real, sim):
        for side in ("port", "starboard"):
            n = normalize(downsample_bins(getattr(swath, side), 256))
            assert np.abs(n).max() <= CLIP
            assert abs(float(np.median(n))) < 0.1
            spread = np.subtract(*np.percentile(n, [75, 25]))
            assert 0.1 < spread < 2.5


def test_running_statistic_is_centred_with_one_value_per_sample() -> None:
    values = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, np.nan, 8.0])
    # Width 3: each sample's neighbours; at the ends only the samples that exist.
    np.testing.assert_allclose(running_statistic(values, 3, np.nanmean), [1.5, 2, 3, 4, 5, 5.5, 7, 8])
    # An even width takes one sample more (a window of 4 has no centre), never one value more:
    # before, 4 gave 9 values for 8 samples and a tracker setting of median_pings 16 failed.
    np.testing.assert_allclose(running_statistic(values, 4, np.nanmean), running_statistic(values, 5, np.nanmean))
    assert running_statistic(values, 4, np.nanmedian).shape == values.shape
    assert np.isnan(running_statistic(np.full(4, np.nan), 3, np.nanmedian)).all()


def test_centred_windows_pool_along_the_last_axis() -> None:
    values = np.arange(8.0).reshape(2, 4)
    windows = centred_windows(values, 3)
    assert windows.shape == (2, 4, 3)
    np.testing.assert_array_equal(windows[1, 0], [np.nan, 4.0, 5.0])
    np.testing.assert_array_equal(windows[0, 3], [2.0, 3.0, np.nan])


def test_true_runs_are_the_consecutive_true_stretches_in_order() -> None:
    runs = true_runs(np.array([True, True, False, False, True, False, True, True, True]))
    assert [r.tolist() for r in runs] == [[0, 1], [4], [6, 7, 8]]
    assert true_runs(np.zeros(5, bool)) == []


def test_prefix_sums_give_window_sums_from_a_leading_zero() -> None:
    values = np.array([[1.0, 2.0, 3.0, 4.0], [0.5, -1.0, 0.0, 2.0]])
    sums = prefix_sums(values)
    assert sums.shape == (2, 5) and sums.dtype == np.float64
    np.testing.assert_array_equal(sums[0], [0.0, 1.0, 3.0, 6.0, 10.0])
    assert sums[1, 4] - sums[1, 1] == 1.0  # samples 1-3 of the second row
    np.testing.assert_array_equal(prefix_sums(values > 0.6)[:, -1], [4.0, 1.0])  # booleans count
