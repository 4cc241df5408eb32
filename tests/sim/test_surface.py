"""The simulated sea surface against hand-computed ranges: echo onset, its law, multipath, blanking."""

from __future__ import annotations

import numpy as np

from sssbathy.sim.settings import resolve_settings
from sssbathy.sim.simulate import sonar_depth
from sssbathy.sim.sonar import SonarSpec, TerrainSampler, form_line
from sssbathy.sim.surface import SurfaceSpec, surface_echo, surface_shape, wave_elevation
from tests.sim.test_physics import _flat, _track

DEPTH = 12.0  # the flat seabed of test_physics
QUIET = dict(looks=1e9, noise_level=0.0, tvg_error=0.0, specular_strength=0.0)


def test_surface_law_is_one_at_twice_the_depth_and_zero_before_the_surface() -> None:
    d = np.array([2.0])
    edges = np.array([1.9, 1.999, 3.999, 4.001])
    shape = surface_shape(edges[:-1], edges[1:], d, exponent=2.0)[0]
    assert shape[0] == 0.0  # the bin ends before the surface
    assert abs(shape[2] - 1.0) < 1e-3  # narrow bin at r = 2 d: the normalisation
    # The bin from the surface on: d (acos(d / hi) - acos(d / lo)) / dr, by hand for n = 2.
    lo, hi = 1.999, 3.999
    expected = 2.0 * (np.arccos(2.0 / hi) - 0.0) / (hi - lo) / (0.25 * 2 / np.sqrt(3))
    assert abs(shape[1] - expected) / expected < 0.01


def test_surface_echo_starts_at_the_sonar_depth() -> None:
    for depth_m in (0.3, 2.0, 7.5):
        dr = 0.05
        echo = surface_echo(400, dr, np.full(200, depth_m), SurfaceSpec(level=0.5, sea_state=0.0), 1000.0,
                            rng=np.random.default_rng(1))
        first = np.argmax(echo > 0, axis=1)
        # Sea state 0: no waves, so every ping's echo starts in the bin holding r = depth.
        assert np.all(first == int(depth_m / dr)), depth_m
        # Mean level at r = 2 d is `level` times the reference (speckle and fluctuation average out).
        at = int(2 * depth_m / dr)
        assert abs(echo[:, at].mean() / 500.0 - 1.0) < 0.25


def test_waves_have_their_height_and_the_pierson_moskowitz_period() -> None:
    for sea_state in (2.0, 4.0):
        spec = SurfaceSpec(level=0.5, sea_state=sea_state)
        rms, peak = spec.wave_rms_m(False), spec.peak_period_s
        assert abs(peak - 5.0 * np.sqrt(4.0 * rms)) < 1e-9  # Tp = 5 sqrt(Hs), Hs = 4 RMS
        rate = 12.0
        wave = wave_elevation(int(400 * peak * rate), rate, rms, peak, np.random.default_rng(3))
        assert abs(np.std(wave) - rms) < 0.06 * rms
        # Mean zero up-crossing period: sqrt(m0 / m2) of the spectrum, by hand for Pierson-Moskowitz
        # (m_n ~ Gamma(1 - n / 4) (1.25 f_p^4)^(n / 4 - 1)): Tp / (1.25^0.25 pi^0.25) = 0.710 Tp.
        up = np.count_nonzero((wave[:-1] < 0) & (wave[1:] >= 0))
        assert abs(wave.size / rate / up - 0.710 * peak) < 0.05 * peak, sea_state
    # A short line still has waves of the right period (drawn over 20 periods, then cut).
    short = wave_elevation(30, 10.0, 0.5, 6.0, np.random.default_rng(4))
    assert short.size == 30 and np.all(np.isfinite(short)) and np.std(short) > 0
    assert np.all(wave_elevation(50, 10.0, 0.0, 6.0, np.random.default_rng(4)) == 0)


def test_waves_move_the_onset_by_their_height() -> None:
    spec = SurfaceSpec(level=0.5, sea_state=3.0)
    rms = spec.wave_rms_m(False)  # 0.875 / 4 m
    wave = wave_elevation(6000, 10.0, rms, spec.peak_period_s, np.random.default_rng(2))
    echo = surface_echo(400, 0.02, 3.0 + wave, spec, 1000.0, rng=np.random.default_rng(2))
    onset = (np.argmax(echo > 0, axis=1) + 0.5) * 0.02
    assert np.all(np.abs(onset - (3.0 + wave)) <= 0.02)  # each ping's echo starts at its surface
    # 4.7 s waves over 600 s: about 130 of them, so the mean is known to about a tenth of their RMS.
    assert abs(np.mean(onset) - 3.0) < 0.3 * rms
    assert abs(np.std(onset) - rms) < 0.2 * rms
    assert abs(SurfaceSpec(sea_state=3.0).wave_rms_m(True) - 0.2 * rms) < 1e-12  # a hull rides the waves


def test_both_sides_see_the_same_waves() -> None:
    line = _line(SurfaceSpec(level=0.5, sea_state=4.0, looks=1e9), pings=400, hull_mounted=False)
    onsets = [np.argmax(getattr(line, side) > 0, axis=1) for side in ("port", "starboard")]
    assert np.std(onsets[0]) > 3  # the waves move the onset by several 5 cm bins
    assert np.all(onsets[0] == onsets[1])


def _line(surface: SurfaceSpec, draft: float = 2.0, pings: int = 40, hull_mounted: bool = True):
    sonar = SonarSpec(range_m=30.0, samples=600, beam_width_deg=1e5, gain=1000.0, surface=surface, **QUIET)
    return form_line(TerrainSampler(_flat()), _track(pings), np.full(pings, draft), sonar, np.random.default_rng(0),
                     surface_rng=np.random.default_rng(1), hull_mounted=hull_mounted)


def test_surface_echo_in_the_waterfall_before_the_seabed() -> None:
    line = _line(SurfaceSpec(level=0.5, sea_state=0.0, looks=1e9))
    r = (np.arange(600) + 0.5) * 0.05
    image = line.starboard.astype(float)
    assert np.all(image[:, r < 2.0 - 0.05] == 0)  # nothing before the surface at 2 m
    assert np.all(image[:, (r > 2.05) & (r < 9.9)].mean(axis=1) > 0)  # the band, before the seabed at 10 m
    # The truth is untouched: the water column still ends at the altitude.
    first_seabed = np.argmax(line.truth_code["starboard"] == 0, axis=1)
    assert np.all(np.abs(r[first_seabed] - 10.0) <= 0.05)


def test_multipath_copy_starts_at_the_water_depth() -> None:
    plain = _line(SurfaceSpec()).starboard.astype(float).mean(axis=0)
    bounced = _line(SurfaceSpec(multipath=1.0)).starboard.astype(float).mean(axis=0)
    r = (np.arange(600) + 0.5) * 0.05
    extra = bounced - plain
    # The once-bounced seabed appears from slant range (altitude + (depth + draft)) / 2 = water depth on.
    assert np.all(np.abs(extra[r < DEPTH - 0.1]) <= 1.0)
    onset = r[np.argmax(extra > 0.2 * extra.max())]
    assert abs(onset - DEPTH) <= 0.15


def test_near_range_blanking_zeroes_the_samples() -> None:
    image = _line(SurfaceSpec(level=0.5, blanking_m=3.0)).starboard
    r = (np.arange(600) + 0.5) * 0.05
    assert np.all(image[:, r < 3.0] == 0)
    assert np.all(image[:, (r > 3.0) & (r < 4.0)].max(axis=1) > 0)


def test_towed_sonar_keeps_its_depth_above_the_seabed() -> None:
    settings, _ = resolve_settings("tiny", {"platform": "towed", "tow_depth_m": 20.0, "tow_min_altitude_m": 2.0}, 0)
    nadir = np.full(100, 10.0)
    np.testing.assert_allclose(sonar_depth(nadir, settings), 8.0)  # raised: 2 m above a 10 m seabed
    settings, _ = resolve_settings("tiny", {"platform": "towed", "tow_depth_m": 3.0}, 0)
    np.testing.assert_allclose(sonar_depth(nadir, settings), 3.0)


def test_randomize_draws_the_surface_and_the_platform_and_keeps_the_earlier_draws() -> None:
    seen = set()
    for seed in range(12):
        settings, drawn = resolve_settings("tiny", {"randomize": True}, seed)
        for name in ("surface_echo", "sea_state", "multipath", "near_blanking_m", "tow_depth_m", "platform"):
            assert name in drawn
        seen.add(settings.platform)
        # The parameters drawn before the surface existed come first, from the same stream.
        rng = np.random.default_rng([seed, 7])
        assert drawn["scatter_exponent"] == rng.uniform(1.0, 3.5)
    assert seen == {"hull", "towed", "auv"}
