"""Intensity normalisation: sonar-specific factors cancel; the real recording looks like the simulated ones."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sssbathy.intensity import CLIP, downsample_bins, downsample_mean_valid, normalize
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
