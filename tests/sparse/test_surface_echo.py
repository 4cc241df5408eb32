"""Bottom tracking with a sea-surface echo before and after the seabed, and on the real Iver2 line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sssbathy.formats.npz import load_swath
from sssbathy.sim.settings import resolve_settings
from sssbathy.sim.simulate import load_truth, simulate_survey
from sssbathy.sparse.bottom_track import TrackerSettings, track_bottom
from sssbathy.sparse.surface_echo import MIN_AT_SURFACE, SurfaceFinding, _kept_at_the_seabed_nearby, _SideReading
from sssbathy.formats import read_swath


def _towed_line(tmp: Path, sonar_depth: float, altitude: float, surface_echo: float = 0.5, seed: int = 5):
    """One 60 m line of a towed sonar over a flat-ish seabed, as in benchmarks/surface_echo.py."""
    water = sonar_depth + altitude
    settings, _ = resolve_settings("tiny", dict(
        lines=1, crossing_lines=0, platform="towed", tow_depth_m=sonar_depth, tow_min_altitude_m=0.5,
        min_depth_m=water - 0.5, max_depth_m=water + 0.5, boulders_per_ha=30.0, range_m=30.0, samples=1024,
        beam_tilt_deg=30.0, beam_width_deg=60.0, surface_echo=surface_echo, sea_state=2.0, multipath=0.15,
        near_blanking_m=0.5), seed)
    survey = simulate_survey(settings, tmp, seed)
    swath, truth = load_swath(survey.lines_npz[0]), load_truth(survey.truth[0])
    return swath, truth["nadir_depth_m"] - swath.sensor_depth_m


def _errors(swath, true_altitude, **settings) -> tuple[float, float]:
    error = track_bottom(swath, TrackerSettings(**settings)).altitude_m - true_altitude
    off = ~np.isfinite(error) | (np.abs(np.nan_to_num(error, nan=np.inf)) > 0.5)
    return float(np.nanmedian(np.abs(error))), float(off.mean())


@pytest.fixture(scope="module")
def before(tmp_path_factory):
    """Sonar 2 m deep, 4 m above the seabed: the surface echo starts 2 m before the seabed."""
    return _towed_line(tmp_path_factory.mktemp("before"), 2.0, 4.0)


def test_surface_echo_before_the_seabed_is_rejected(before) -> None:
    swath, true_altitude = before
    # Without the check the path tracker takes the surface (2 m early) in most pings ...
    median, off = _errors(swath, true_altitude, surface_echo=False)
    assert median > 0.8 and off > 0.5
    # ... with it, the seabed (measured: 0.030 m, 0.1 %).
    median, off = _errors(swath, true_altitude)
    assert median < 0.08 and off < 0.02
    track = track_bottom(swath)
    assert all(finding.rejected for finding in track.surface.values())
    assert all(finding.expected_m == pytest.approx((2.0, 2.0)) for finding in track.surface.values())


def test_per_ping_tracker_rejects_it_too(before) -> None:
    swath, true_altitude = before
    median, _ = _errors(swath, true_altitude, method="ping", surface_echo=False)
    assert median > 1.5
    median, off = _errors(swath, true_altitude, method="ping")
    assert median < 0.1 and off < 0.25  # measured 0.058 m, 15.8 % (docs/sparse.md: the per-ping tracker's limit)


def test_surface_echo_after_the_seabed_changes_nothing(tmp_path: Path) -> None:
    swath, true_altitude = _towed_line(tmp_path, 3.0, 2.0)
    with_check = track_bottom(swath)
    without = track_bottom(swath, TrackerSettings(surface_echo=False))
    np.testing.assert_array_equal(with_check.altitude_m, without.altitude_m)
    median, off = _errors(swath, true_altitude)
    assert median < 0.05 and off < 0.01  # measured 0.009 m, 0.1 %
    assert not any(finding.rejected for finding in with_check.surface.values())


def test_no_sensor_depth_means_no_check(before) -> None:
    swath, _ = before
    unknown = swath.sensor_depth_m.copy()
    swath.sensor_depth_m[:] = 0.0  # what a file without a depth sensor records
    try:
        track = track_bottom(swath)
        assert all(finding.expected_m is None for finding in track.surface.values())
        assert "not checked" in track.surface["port"].describe()
        # The depth given by hand stands in for the recorded one.
        track = track_bottom(swath, TrackerSettings(sonar_depth_m=2.0))
        assert all(finding.rejected for finding in track.surface.values())
    finally:
        swath.sensor_depth_m[:] = unknown


def test_real_iver2_line_is_unchanged() -> None:
    # The AUV is 14-23 m deep and 3-11 m above the seabed: its surface echo comes after the seabed.
    from tests.conftest import EXAMPLE_XTF, SHARED_XTF

    path = SHARED_XTF / "scotsman-iver2.xtf"
    swath = read_swath(path if path.is_file() else EXAMPLE_XTF)
    with_check = track_bottom(swath)
    np.testing.assert_array_equal(with_check.altitude_m, track_bottom(swath, TrackerSettings(surface_echo=False)).altitude_m)
    for finding in with_check.surface.values():
        assert finding.expected_m[0] > 14.0 and finding.at_surface < MIN_AT_SURFACE
        assert "not where the seabed was picked" in finding.describe()


def test_finding_lines_name_what_happened() -> None:
    assert "rejected as the surface" in SurfaceFinding((2.0, 2.1), 300, 500, 250, 50).describe()
    assert "kept" in SurfaceFinding((2.0, 2.1), 300, 500, 0).describe()


def test_a_band_as_bright_as_the_seabed_is_rejected(tmp_path: Path) -> None:
    # Echo strength 1: the band's onset is about as bright as the seabed's first echo, so only
    # the band's fade before the seabed tells them apart (measured: 0.030 m, 0.0 % off).
    swath, true_altitude = _towed_line(tmp_path, 2.0, 6.0, surface_echo=1.0)
    median, off = _errors(swath, true_altitude, surface_echo=False)
    assert median > 3.0
    median, off = _errors(swath, true_altitude)
    assert median < 0.1 and off <= 0.01


def test_seabed_at_the_surface_range_keeps_its_picks(tmp_path: Path) -> None:
    # Sonar 2 m deep, 2 m above the seabed: the surface echo lies on the seabed's onset. No ping
    # finds a seabed beyond it that stays bright, so nothing is rejected (measured: 0.017 m, 0.1 %).
    swath, true_altitude = _towed_line(tmp_path, 2.0, 2.0)
    track = track_bottom(swath)
    assert not any(finding.rejected for finding in track.surface.values())
    assert all(finding.at_surface >= MIN_AT_SURFACE for finding in track.surface.values())
    median, off = _errors(swath, true_altitude)
    assert median < 0.05 and off < 0.01


def test_seabed_a_few_decimetres_behind_the_surface_echo_is_found(tmp_path: Path) -> None:
    # Sonar 2 m deep, 2.24-2.38 m above the seabed: the seabed starts 0.2-0.4 m into the band, and
    # brighter than the band it was taken for the band's peak and divided out with it, leaving the
    # band's onset (measured: 0.273 m at 0b0e670, before the peak was bounded; 0.017 m and 0.0 % now).
    swath, true_altitude = _towed_line(tmp_path, 2.0, 2.3)
    assert np.percentile(true_altitude - swath.sensor_depth_m, 5) > 0.2
    median, off = _errors(swath, true_altitude)
    assert median < 0.08 and off <= 0.01


def test_the_band_is_decided_where_the_seabed_lies_behind_it(tmp_path: Path) -> None:
    # Sonar 2 m deep over a seabed 1.7-2.3 m below it (seed 7): the seabed lies before the surface
    # range for most of the line and behind it at one end. The re-picks there decide for the band
    # only around them; decided for the whole line, the seabed's own first picks elsewhere were
    # dropped as the band (measured in a trial: 70 % of pings untracked; 0.047 m and 0.0 % now).
    swath, true_altitude = _towed_line(tmp_path, 2.0, 2.0, seed=7)
    track = track_bottom(swath)
    assert any(finding.rejected for finding in track.surface.values())
    median, off = _errors(swath, true_altitude)
    assert median < 0.08 and off <= 0.01


def test_surface_echo_off_the_recorded_depth_is_still_found(before) -> None:
    # The echo starts up to half a metre from the recorded depth (a swell, a depth sensor mounted
    # above the transducer): recorded 0.4 m too deep here.
    swath, true_altitude = before
    recorded = swath.sensor_depth_m.copy()
    swath.sensor_depth_m[:] = recorded + 0.4
    try:
        median, off = _errors(swath, true_altitude, surface_echo=False)
        assert median > 0.8
        median, off = _errors(swath, true_altitude)
        assert median < 0.08 and off < 0.02
    finally:
        swath.sensor_depth_m[:] = recorded


def test_shallow_line_to_long_range_is_tracked(tmp_path: Path) -> None:
    # Sonar 1 m deep, 2 m above the seabed, 30 m range: the water in front of the seabed is a few
    # quiet samples, and most of the ping is a seabed that fades. The two-class test alone dropped
    # every port ping, and the path ran to the end of the ping, where no seabed follows.
    from sssbathy.sparse.bottom_track import pick_side

    swath, true_altitude = _towed_line(tmp_path, 1.0, 2.0)
    port = pick_side(swath.port, swath.sample_spacing_m, TrackerSettings(surface_echo=False))
    assert np.isfinite(port).mean() > 0.5  # measured 54.5 %
    assert np.nanmedian(np.abs(port - true_altitude)) < 0.05
    # With the surface check (starboard's first picks are the surface): measured 0.021 m, 0.0 % off.
    median, off = _errors(swath, true_altitude)
    assert median < 0.05 and off < 0.01


def test_dropped_surface_picks_at_the_line_ends_take_the_nearest_pick() -> None:
    from sssbathy.sparse.bottom_track import _hold_dropped_ends

    values = np.r_[np.full(3, np.nan), 4.0, 4.2, np.full(5, np.nan)]
    dropped = np.ones(values.size, dtype=bool)
    held = _hold_dropped_ends(values, dropped, max_gap=5)
    np.testing.assert_array_equal(held, np.r_[4.0, 4.0, 4.0, 4.0, 4.2, np.full(5, 4.2)])
    # Longer than max_gap, or not every ping of the run dropped as the surface: left untracked.
    assert np.isnan(_hold_dropped_ends(values, dropped, max_gap=4)[5:]).all()
    assert np.isfinite(_hold_dropped_ends(values, dropped, max_gap=4)[:3]).all()
    partly = dropped.copy()
    partly[0] = False  # a ping with no pick at all, not a surface pick
    assert np.isnan(_hold_dropped_ends(values, partly, max_gap=5)[:3]).all()


def test_surface_picks_at_the_seabed_found_nearby_are_kept() -> None:
    # Port: the band's onset picked at 2.05 m everywhere, the seabed found beyond it at 2.35 m in
    # pings 0-149. Starboard: its first picks in pings 100-149 are the seabed itself (2.30 m), not
    # replaced; the others are the band's onset.
    pings = 300
    port_take = np.arange(pings) < 150
    port_again = np.where(port_take, 2.35, np.nan)
    finding = SurfaceFinding((2.0, 2.0), pings, pings, int(port_take.sum()))
    port = _SideReading(np.full(pings, 2.05), port_again, port_take, ~port_take, finding)
    starboard_picks = np.full(pings, 2.05)
    starboard_picks[100:150] = 2.30
    starboard = _SideReading(starboard_picks, np.full(pings, np.nan), np.zeros(pings, bool), np.ones(pings, bool), finding)
    kept = _kept_at_the_seabed_nearby({"port": port, "starboard": starboard}, spacing=0.03)
    # Within 0.1 m of the seabed found within 64 pings: the seabed itself, no longer rejected.
    assert not kept["starboard"].rejected[100:150].any()
    # The band's onset, 0.3 m before it, and pings with no seabed found nearby stay rejected.
    assert kept["starboard"].rejected[:100].all() and kept["starboard"].rejected[150:].all()
    np.testing.assert_array_equal(kept["port"].rejected, port.rejected)
    np.testing.assert_array_equal(kept["port"].take, port.take)
