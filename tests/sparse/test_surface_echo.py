"""Bottom tracking with a sea-surface echo before and after the seabed, and on the real Iver2 line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sssbathy.formats.npz import load_swath
from sssbathy.sim.settings import resolve_settings
from sssbathy.sim.simulate import load_truth, simulate_survey
from sssbathy.sparse.bottom_track import TrackerSettings, track_bottom
from sssbathy.sparse.surface_echo import (BLOCK_PINGS, FOLLOW_PINGS, MIN_AT_SURFACE, SEABED_HELD, SEABED_LIFT,
                                          SurfaceFinding, _dropped_beside_the_other_sides_band, _extrapolate_fading,
                                          _kept_at_the_seabed, _SideReading, _without_repicks_beyond_a_shadow,
                                          follow_pings, followed_surfaces, reject_surface_echo_on_sides, surface_picks)
from sssbathy.formats import read_swath


def _towed_line(tmp: Path, sonar_depth: float, altitude: float, surface_echo: float = 0.5, seed: int = 5, **overrides):
    """One 60 m line of a towed sonar over a flat-ish seabed, as in benchmarks/surface_echo.py."""
    water = sonar_depth + altitude
    settings, _ = resolve_settings("tiny", dict(
        lines=1, crossing_lines=0, platform="towed", tow_depth_m=sonar_depth, tow_min_altitude_m=0.5,
        min_depth_m=water - 0.5, max_depth_m=water + 0.5, boulders_per_ha=30.0, range_m=30.0, samples=1024,
        beam_tilt_deg=30.0, beam_width_deg=60.0, surface_echo=surface_echo, sea_state=2.0, multipath=0.15,
        near_blanking_m=0.5) | overrides, seed)
    survey = simulate_survey(settings, tmp, seed)
    swath, truth = load_swath(survey.lines_npz[0]), load_truth(survey.truth[0])
    return swath, truth["nadir_depth_m"] - swath.sensor_depth_m


def _errors(swath, true_altitude, **settings) -> tuple[float, float]:
    error = track_bottom(swath, TrackerSettings(**settings)).altitude_m - true_altitude
    return float(np.nanmedian(np.abs(error))), _share_off(error)


def _share_off(error: np.ndarray) -> float:
    """The share of pings untracked or off by more than 0.5 m."""
    off = ~np.isfinite(error) | (np.abs(np.nan_to_num(error, nan=np.inf)) > 0.5)
    return float(off.mean())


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


# A seabed that rises slowly out of the band's bright tail (steps 2 and 4). Measured at eef34b7:
# - sonar 5 m deep, 6 m above the seabed: the band's onset is brighter than the seabed, whose onset
#   1 m behind it lifts the band's fading tail by less than twice along parts of the line; 1.06 m,
#   100 % of pings off (the surface picks stood), 0.20 m and 2.1 % now (the re-picks start a few
#   decimetres into the seabed's slow rise);
# - sonar 3 m deep, 3.6-4.1 m above the seabed (seed 10): over the line's first pings the seabed
#   lies 0.6 m behind the band, where its tail is still bright; 2.4 % of pings off (the first 21,
#   the band), 0.0 % now.
@pytest.mark.parametrize("sonar_depth, altitude, seed, median_max, off_max", [
    pytest.param(5.0, 6.0, 5, 0.25, 0.03, id="band brighter than the seabed"),
    pytest.param(3.0, 4.0, 10, 0.05, 0.01, id="seabed near the band at the line's start"),
])
def test_a_seabed_rising_slowly_out_of_the_bands_tail_is_found(tmp_path: Path, sonar_depth: float, altitude: float,
                                                                 seed: int, median_max: float, off_max: float) -> None:
    swath, true_altitude = _towed_line(tmp_path, sonar_depth, altitude, seed=seed)
    median, off = _errors(swath, true_altitude)
    assert median < median_max and off <= off_max


def test_the_bands_fade_is_continued_from_where_the_seabed_lifts_it() -> None:
    # A band fading as range**-6 from its peak at index 2; a seabed from index 40 on that lifts the
    # profile to 1.3 times the band's last level there and to 3 times from index 60.
    first_range_bins, onset = 100.0, 10
    r = first_range_bins + np.arange(120, dtype=np.float64)
    band = 1000.0 * (r / r[2]) ** -6.0
    band[:2] = 0.0

    def fading(profile: np.ndarray) -> np.ndarray:
        out = profile.copy()
        out[2:] = np.minimum.accumulate(profile[2:])
        return out

    profile = band.copy()
    profile[40:] = 1.3 * band[39]
    profile[60:] = 3.0 * band[39]
    out = _extrapolate_fading(profile, fading(profile), 2, first_range_bins, onset)
    # Up to the seabed's onset the band is as measured; from it on the fitted fade, not the held level.
    np.testing.assert_allclose(out[:40], fading(profile)[:40])
    np.testing.assert_allclose(out[40:], band[40:], rtol=0.02)
    # A lift above SEABED_HELD for the window is a seabed too, from its start.
    held = np.r_[band[:40], np.full(80, 1.1 * SEABED_HELD * band[39])]
    out = _extrapolate_fading(held, fading(held), 2, first_range_bins, onset)
    np.testing.assert_allclose(out[40:], band[40:], rtol=0.02)
    # A lift under SEABED_HELD that never reaches twice the fading level is no seabed: the level is
    # held. So is one under SEABED_LIFT, or shorter than the window, before the rise: the fade is
    # continued from where the profile reaches twice the level.
    for held, start in ((np.r_[band[:40], np.full(80, 0.95 * SEABED_HELD * band[39])], None),
                        (np.r_[band[:40], np.full(20, 0.95 * SEABED_LIFT * band[39]), np.full(60, 3.0 * band[39])], 60),
                        (np.r_[band[:40], np.full(onset - 1, 1.6 * band[39]), band[40 + onset - 1:60],
                               np.full(60, 3.0 * band[39])], 60)):
        out = _extrapolate_fading(held, fading(held), 2, first_range_bins, onset)
        if start is None:
            np.testing.assert_allclose(out, fading(held))
        else:
            np.testing.assert_allclose(out[:start], fading(held)[:start])
            assert out[start + 5] < 0.9 * fading(held)[start + 5]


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


def test_the_seabeds_own_picks_stand_where_it_lies_before_the_surface_range(tmp_path: Path) -> None:
    # Sonar 2 m deep over a seabed 1.7-2.3 m below it (seed 7): the seabed lies before the surface
    # range for most of the line and 0.2-0.3 m behind it at one end. Decided for the whole line
    # by the band there, the seabed's own first picks elsewhere were dropped as the band (measured
    # in a trial: 70 % of pings untracked). With the simulator's 2.7 s waves the re-track finds
    # the seabed behind the band at that end in 46-112 of its 125 pings per side, under the line's
    # MIN_REPICKED_SHARE, so the band's picks stand there, 0.15-0.26 m short (measured: 0.018 m,
    # 0.0 % off over the line).
    swath, true_altitude = _towed_line(tmp_path, 2.0, 2.0, seed=7)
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
    assert np.isfinite(port).mean() > 0.4  # measured 45.8 %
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
    # A ping whose pick the along-track checks left out, between the band's dropped picks and the
    # first tracked ping, is part of the run; a run of such pings alone is no band's.
    between = dropped.copy()
    between[2] = False
    left_out = ~between
    held = _hold_dropped_ends(values, between, max_gap=5, left_out=left_out)
    np.testing.assert_array_equal(held[:3], [4.0, 4.0, 4.0])
    assert np.isnan(_hold_dropped_ends(values, between, max_gap=5)[:3]).all()
    none_dropped = np.zeros(values.size, dtype=bool)
    assert np.isnan(_hold_dropped_ends(values, none_dropped, max_gap=5, left_out=np.ones(values.size, bool))[:3]).all()


def test_a_line_that_starts_in_the_band_takes_the_nearest_seabed_pick(tmp_path: Path) -> None:
    # Sonar 3 m deep over 4 m at sea state 5, seed 31: both sides pick a crest's band over the
    # line's first 9-10 pings, dropped as an excursion; the next ping's pick, on its way to the
    # seabed, is left out along track. Holding only runs of dropped pings left 11 pings untracked
    # (1.3 % of pings off).
    swath, true_altitude = _towed_line(tmp_path, 3.0, 4.0, seed=31, sea_state=5.0)
    median, off = _errors(swath, true_altitude)
    assert median < 0.05 and off < 0.01  # measured 0.026 m, 0.0 %


def test_a_few_picks_left_among_dropped_surface_picks_are_removed() -> None:
    from sssbathy.sparse.bottom_track import _without_islands_among_dropped

    # The seabed at 6.2 m, a gap whose surface picks were dropped in pings 22-29 and 33-40, and
    # three picks 2.4 m short between: removed, and the 21 pings left are bridged.
    values = np.full(61, 6.2)
    values[20:30], values[30:33], values[33:41] = np.nan, 3.8, np.nan
    dropped = np.zeros(values.size, dtype=bool)
    dropped[22:30] = dropped[33:41] = True
    out = _without_islands_among_dropped(values, dropped, 5, 50, 0.3)
    assert np.isnan(out[20:41]).all()
    np.testing.assert_array_equal(out[:20], values[:20])
    np.testing.assert_array_equal(out[41:], values[41:])
    # Beside no dropped ping, or longer than five pings, or at the line's start: it stands.
    assert np.isfinite(_without_islands_among_dropped(values, np.zeros(values.size, bool), 5, 50, 0.3)[30:33]).all()
    longer = values.copy()
    longer[27:33] = 3.8
    assert np.isfinite(_without_islands_among_dropped(longer, dropped, 5, 50, 0.3)[27:33]).all()
    # On the line through the seabed either side (within 0.3 m), or where the gap left would be
    # longer than is bridged (here 20 pings): it stands.
    on_bridge = values.copy()
    on_bridge[30:33] = 6.0
    np.testing.assert_array_equal(_without_islands_among_dropped(on_bridge, dropped, 5, 50, 0.3), on_bridge)
    assert np.isfinite(_without_islands_among_dropped(values, dropped, 5, 20, 0.3)[30:33]).all()
    head = np.r_[np.nan, 3.8, 3.8, np.full(5, np.nan), np.full(10, 6.2)]
    np.testing.assert_array_equal(_without_islands_among_dropped(head, np.ones(head.size, bool), 5, 50, 0.3), head)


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
    readings = {"port": port, "starboard": starboard}
    surface, spacing = np.full(pings, 2.0), np.full(pings, 0.03)
    kept = _kept_at_the_seabed(readings, {side: surface_picks(r.picks, surface, spacing) for side, r in readings.items()}, 0.03)
    # Within 0.1 m of the seabed found within 64 pings: the seabed itself, no longer rejected.
    assert not kept["starboard"].rejected[100:150].any()
    # The band's onset, 0.3 m before it, and pings with no seabed found nearby stay rejected.
    assert kept["starboard"].rejected[:100].all() and kept["starboard"].rejected[150:].all()
    np.testing.assert_array_equal(kept["port"].rejected, port.rejected)
    np.testing.assert_array_equal(kept["port"].take, port.take)


def test_a_seabed_at_the_surface_range_under_waves_stands_where_one_side_picks_the_trough() -> None:
    # Both sides' first picks lie in the surface window; port's re-track found the seabed at 2.2 m
    # in pings 0-49 and nowhere else, starboard's nowhere. Port picks 1.77 m (a trough over the
    # sonar brings the surface nearer than its 2.0 m depth), starboard 2.05 m: of the two echoes
    # the ping's sides put apart, the nearer is the band's onset and the further, within 0.3 m of
    # the seabed found nearby, the seabed, which stands. Far from any new pick, or with the two
    # sides closer than the tracker tells apart, they stay rejected.
    pings = 300
    finding = SurfaceFinding((2.0, 2.0), pings, pings, 50)
    took = np.arange(pings) < 50

    def reading(pick: float, take: np.ndarray, seabed_m: float) -> _SideReading:
        return _SideReading(np.full(pings, pick), np.where(take, seabed_m, np.nan), take, ~take, finding)

    def kept(port: float, starboard: float, resolution: float = 0.0, seabed_m: float = 2.2,
             surface_m: float = 2.0) -> dict[str, _SideReading]:
        readings = {"port": reading(port, took, seabed_m), "starboard": reading(starboard, np.zeros(pings, bool), seabed_m)}
        surface, spacing = np.full(pings, surface_m), np.full(pings, 0.03)
        at_surface = {side: surface_picks(r.picks, surface, spacing) for side, r in readings.items()}
        assert all(m.all() for m in at_surface.values())  # both sides' first picks lie at the surface range
        return _kept_at_the_seabed(readings, at_surface, 0.03, resolution)

    trough = kept(1.77, 2.05)
    assert trough["port"].rejected[50:].all()
    assert not trough["starboard"].rejected[:100].any()  # within 64 pings of the new picks
    assert trough["starboard"].rejected[200:].all()  # no seabed found nearby
    assert kept(2.0, 2.05)["starboard"].rejected.all()  # closer than 0.1 m: both the band's onset
    assert kept(1.77, 2.05, resolution=0.3)["starboard"].rejected.all()  # the per-ping tracker's 0.3 m edge window
    # A sonar 1 m deep, a band in front of a seabed 1.1 m behind its onset: the two sides' onsets
    # apart, but far from the seabed.
    assert kept(1.0, 1.15, seabed_m=2.1, surface_m=1.0)["starboard"].rejected.all()


def test_a_pick_beside_the_other_sides_dropped_band_is_dropped_too() -> None:
    # Port picks the band at 3.0 m in every ping and finds the seabed beyond it at 4.0 m in every
    # fourth; its other surface picks are dropped. Starboard picks a wave crest's band at 3.3 m in
    # pings 100-149, outside its own surface window (not rejected), and the seabed at 3.8 m in
    # pings 150-199, where port's band lies at 3.4 m.
    pings = 300
    index = np.arange(pings)
    finding = SurfaceFinding((2.0, 2.0), pings, pings, pings // 4)
    port_take = index % 4 == 0
    port_picks = np.where((index >= 150) & (index < 200), 3.4, 3.0)
    port = _SideReading(port_picks, np.where(port_take, 4.0, np.nan), port_take, ~port_take, finding)
    starboard_picks = np.full(pings, np.nan)
    starboard_picks[100:150], starboard_picks[150:200] = 3.3, 3.8
    nothing = np.zeros(pings, bool)
    starboard = _SideReading(starboard_picks, np.full(pings, np.nan), nothing, nothing, finding)
    readings = {"port": port, "starboard": starboard}
    checked = _dropped_beside_the_other_sides_band(readings, np.ones(pings, bool), 0.03)["starboard"].rejected
    crest = (index >= 100) & (index < 150)
    # Within 0.5 m of port's dropped band, 0.7 m before the seabed found nearby: the band.
    np.testing.assert_array_equal(checked[crest], ~port_take[crest])
    # Within 0.3 m of the seabed nearby: the seabed, which stands; so does everything where the
    # line did not decide for the band.
    assert not checked[150:].any()
    assert not _dropped_beside_the_other_sides_band(readings, nothing, 0.03)["starboard"].rejected.any()
    np.testing.assert_array_equal(_dropped_beside_the_other_sides_band(readings, np.ones(pings, bool), 0.03)["port"].rejected,
                                  port.rejected)


def test_new_picks_beyond_a_shadow_are_not_taken() -> None:
    # Both sides' first picks are the band's onset at 2.0 m. Starboard's re-track finds the seabed
    # beyond a ridge's shadow at 3.7 m in pings 90-150; elsewhere the two sides find the seabed at
    # 2.2 m in every other ping between them. Around ping 120 the far re-picks are most of the new
    # picks (61 of the 95 pings with one over 128 pings), so a median would keep them.
    pings = 300
    index = np.arange(pings)
    finding = SurfaceFinding((2.0, 2.0), pings, pings, pings)
    starboard_far = (index >= 90) & (index <= 150)
    port_take = ~starboard_far & (index % 4 == 0)
    starboard_take = starboard_far | (index % 4 == 2)
    port = _SideReading(np.full(pings, 2.0), np.where(port_take, 2.2, np.nan), port_take, ~port_take, finding)
    starboard = _SideReading(np.full(pings, 2.0), np.where(starboard_far, 3.7, np.where(starboard_take, 2.2, np.nan)),
                             starboard_take, ~starboard_take, finding)
    readings = {"port": port, "starboard": starboard}
    at_surface = {side: np.ones(pings, bool) for side in readings}
    checked = _without_repicks_beyond_a_shadow(readings, at_surface, 0.03)
    # 1.5 m beyond the lower quartile of the new picks nearby (2.2 m), more than 3 x 0.3 m.
    assert not checked["starboard"].take[starboard_far].any() and checked["starboard"].rejected[starboard_far].all()
    assert checked["starboard"].finding.repicked == int((starboard_take & ~starboard_far).sum())
    np.testing.assert_array_equal(checked["starboard"].take[~starboard_far], starboard_take[~starboard_far])
    np.testing.assert_array_equal(checked["port"].take, port.take)
    np.testing.assert_array_equal(checked["port"].rejected, port.rejected)
    # A first pick away from the surface range keeps it: not taken, not rejected.
    elsewhere = {"port": at_surface["port"], "starboard": ~starboard_far}
    kept = _without_repicks_beyond_a_shadow(readings, elsewhere, 0.03)["starboard"]
    assert not kept.take[starboard_far].any() and not kept.rejected[starboard_far].any()
    # A seabed sloping from 2.2 m to 5.2 m under the track (3 m over 300 pings) is no shadow.
    slope = 2.2 + 3.0 * index / pings
    sloping = {side: _SideReading(np.full(pings, 2.0), slope, np.ones(pings, bool), np.zeros(pings, bool), finding)
               for side in readings}
    checked = _without_repicks_beyond_a_shadow(sloping, at_surface, 0.03)
    assert all(r.take.all() and not r.rejected.any() for r in checked.values())


def test_seabed_a_quarter_metre_behind_the_surface_range_with_a_ridge_is_tracked(tmp_path: Path) -> None:
    # Sonar 2 m deep, 2.0-2.4 m above the seabed (seed 6). At strength 0.2 the seabed's own first
    # picks, 0.36-0.42 m behind the recorded depth, were replaced by its onset re-found 0.26 m
    # further in, where the division had dimmed it. At 0.5 and 1, starboard's re-track lay beyond a
    # ridge's shadow (3.7 m against the seabed at 2.2 m) for a stretch, and the band's picks around
    # it were dropped, a gap longer than is bridged. Measured at f33583c: 16.7 %, 2.8 % and 9.1 %
    # of pings off; 0.0 % at all three now.
    for strength in (0.2, 0.5, 1.0):
        swath, true_altitude = _towed_line(tmp_path / str(strength), 2.0, 2.0, surface_echo=strength, seed=6)
        median, off = _errors(swath, true_altitude)
        assert median < 0.08 and off <= 0.01, strength


def test_seabed_at_the_surface_range_under_waves_is_tracked(tmp_path: Path) -> None:
    # Sonar 2 m deep, 1.96-2.35 m above the seabed (seed 9): port picks a trough of the surface at
    # 1.77 m for a stretch where starboard has the seabed at 2.0-2.1 m, and that stretch was
    # decided for the band and both dropped (measured at f63bd9b: 0.086 m, 5.5 % off; 0.077 m and
    # 0.0 % now).
    swath, true_altitude = _towed_line(tmp_path, 2.0, 2.0, seed=9)
    median, off = _errors(swath, true_altitude)
    assert median < 0.1 and off <= 0.01


def test_stray_picks_at_the_surface_range_are_no_band() -> None:
    # A sonar 0.5 m below the surface over a seabed at 10 m (dark) rising to a bright echo at 12 m.
    # The first picks are at 10 m but for a few strays in the water column at the surface range;
    # the re-track would pick 12 m. Under 3 % of both sides' pings at the surface: a line without
    # a surface echo, left as it is. The same picks with a fifth of them at the surface are checked.
    pings, n, spacing = 1000, 400, 0.05
    image = np.ones((pings, n), dtype=np.float32)
    image[:, int(12.0 / spacing):] = 100.0
    spacing_m, surface_m = np.full(pings, spacing), np.full(pings, 0.5)

    def retrack(explained: np.ndarray, no_seabed_end: np.ndarray, earliest: np.ndarray) -> np.ndarray:
        return np.full(explained.shape[0], 12.0 + spacing / 2)

    def checked(share: float):
        port = np.full(pings, 10.0)
        port[: int(share * 2 * pings)] = 0.5
        picks = {"port": port, "starboard": np.full(pings, 10.0)}
        return reject_surface_echo_on_sides({"port": image, "starboard": image}, picks, surface_m, spacing_m, retrack,
                                            ping_smoothing=1, persist_m=0.3)

    out, findings = checked(0.02)
    np.testing.assert_array_equal(out["port"][40:], 10.0)
    assert findings["port"].strays and not findings["port"].rejected
    assert "stray" in findings["port"].describe()
    out, findings = checked(0.2)
    assert findings["port"].rejected and not findings["port"].strays
    assert np.nanmedian(out["port"]) == pytest.approx(12.0, abs=spacing)


def test_a_seabed_at_the_surface_range_is_not_replaced_by_the_far_range(tmp_path: Path) -> None:
    # Sonar 2 m deep over a seabed 1.8-2.1 m below it, receiver blanking to 1.2 m (seed 14): the
    # seabed's own echo, at the surface range, is divided out as the band, and the re-track found
    # patches 15-25 m out in the dim far range, in the last metres of the ping, brighter than a
    # shadow before them; taken, 10.7 % of pings were 20 m deep (measured at 8c3c34d; 0.0 % now).
    swath, true_altitude = _towed_line(tmp_path, 2.0, 2.0, seed=14, near_blanking_m=1.2)
    median, off = _errors(swath, true_altitude)
    assert median < 0.05 and off <= 0.01


def _picks_around(surface: np.ndarray, offset: np.ndarray, seed: int, noise_m: float = 0.02) -> np.ndarray:
    return surface + offset + np.random.default_rng(seed).normal(0.0, noise_m, surface.size)


def test_the_surface_range_follows_the_waves() -> None:
    # A swell moves the band's start up to 1.2 m from the recorded 2 m, for hundreds of pings at a
    # time; where the seabed (3 m behind) comes first, the band is not picked.
    pings = 1200
    surface, spacing = np.full(pings, 2.0), np.full(pings, 0.03)
    wave = 1.2 * np.sin(2 * np.pi * np.arange(pings) / 500)
    port, starboard = _picks_around(surface, wave, 1), _picks_around(surface, wave, 2)
    seabed = np.random.default_rng(3).random(pings) < 0.3
    port[seabed] = surface[seabed] + 3.0
    followed = followed_surfaces({"port": port, "starboard": starboard}, surface, spacing)
    inside = slice(BLOCK_PINGS, pings - BLOCK_PINGS)  # the running median lags at the line's ends
    for side in followed.values():
        assert np.max(np.abs(side - surface - wave)[inside]) < 0.15
    # What the waves moved is where the band is looked for: every band pick lies at the surface range.
    assert surface_picks(starboard, followed["starboard"], spacing).mean() > 0.99
    assert surface_picks(starboard, surface, spacing).mean() < 0.6


def _followed_error(depth: float, height: float, period_s: float, rate_hz: float, pings: int, seeds: tuple[int, int],
                    window: int | None = None) -> dict[str, float]:
    """Per side, the largest distance of the followed surface range from the true one away from the
    line's ends, for sinusoidal waves of ``height`` (m) and ``period_s`` under a sonar ``depth`` deep,
    with both sides' first picks on the band; over ``window`` pings (by default follow_pings')."""
    time_s = np.arange(pings) / rate_hz
    surface, spacing = np.full(pings, depth), np.full(pings, 0.03)
    wave = height * np.sin(2 * np.pi * time_s / period_s)
    picks = {"port": _picks_around(surface, wave, seeds[0]), "starboard": _picks_around(surface, wave, seeds[1])}
    following = follow_pings(time_s)
    inside = slice(following, pings - following)
    followed = followed_surfaces(picks, surface, spacing, window or following)
    return {side: float(np.max(np.abs(range_m - surface - wave)[inside])) for side, range_m in followed.items()}


def test_the_surface_range_follows_waves_of_a_few_seconds() -> None:
    # Sea state 4's waves: 6.8 s, up to 1.2 m, pinged at 22.5 Hz (a 30 m range). Over 64 pings
    # (2.8 s) the running median flattened the crests, and the band's picks there lay outside
    # the surface window; over follow_pings' 0.4 s (9 pings) it keeps up.
    assert follow_pings(np.arange(100) / 22.5) == 9
    assert max(_followed_error(2.0, 1.2, 6.8, 22.5, 2000, (10, 11)).values()) < 0.15
    assert _followed_error(2.0, 1.2, 6.8, 22.5, 2000, (10, 11), window=65)["port"] > 0.3


def test_the_surface_range_follows_a_sea_state_5_crest() -> None:
    # Sea state 5's waves (RMS 0.8 m, 9 s) pinged at 10 Hz: crests bring the band's start 2.3 m
    # beyond the recorded 3 m. A reach of 2 m left the followed range 0.45 m short there.
    assert max(_followed_error(3.0, 2.3, 9.0, 10.0, 1800, (12, 13)).values()) < 0.15


def test_the_following_window_is_a_fraction_of_a_second() -> None:
    assert follow_pings(np.arange(100) / 22.5) == 9
    assert follow_pings(np.arange(100) / 6.75) == 5  # at least MIN_FOLLOW_PINGS
    assert follow_pings(np.arange(100) / 40.0) == 17  # 16 pings, made odd (centred)
    assert follow_pings(None) == FOLLOW_PINGS
    assert follow_pings(np.zeros(100)) == FOLLOW_PINGS  # no increasing times


def test_a_band_outside_the_first_window_all_along_is_found() -> None:
    # A line-long crest: the band starts 0.7-1.1 m beyond the recorded depth in every ping.
    pings = 900
    surface, spacing = np.full(pings, 2.0), np.full(pings, 0.03)
    offset = 0.9 + 0.2 * np.sin(2 * np.pi * np.arange(pings) / 600)
    picks = {"port": _picks_around(surface, offset, 4), "starboard": _picks_around(surface, offset, 5)}
    for side in followed_surfaces(picks, surface, spacing).values():
        assert np.max(np.abs(side - surface - offset)[BLOCK_PINGS:-BLOCK_PINGS]) < 0.15


def test_a_seabed_near_the_surface_range_for_a_stretch_is_not_followed() -> None:
    # A deep sonar whose seabed passes 1.5 m nearer than the surface range for a fifth of the line,
    # and lies far from it elsewhere (as at the Iver2 line's start): the surface stays recorded.
    pings = 900
    surface, spacing = np.full(pings, 14.0), np.full(pings, 0.03)
    offset = np.where(np.arange(pings) < 180, -1.5, -6.0)
    picks = {"port": _picks_around(surface, offset, 6), "starboard": _picks_around(surface, offset, 7)}
    for side in followed_surfaces(picks, surface, spacing).values():
        np.testing.assert_array_equal(side, surface)


def test_a_seabed_before_the_surface_range_all_along_is_not_followed() -> None:
    # A sonar 3 m deep, 2.3 m above the seabed: its first picks lie 0.7 m before the recorded depth,
    # and 0.45 m before it for a stretch, within the first window, from where the range walks on.
    pings = 900
    surface, spacing = np.full(pings, 3.0), np.full(pings, 0.03)
    offset = np.where((np.arange(pings) >= 600) & (np.arange(pings) < 700), -0.45, -0.7)
    picks = {"port": _picks_around(surface, offset, 10), "starboard": _picks_around(surface, offset, 11)}
    for side in followed_surfaces(picks, surface, spacing).values():
        np.testing.assert_array_equal(side, surface)
    # Seeded further out only: the seabed 0.7 m before the recorded depth in every ping.
    offset = np.full(pings, -0.7)
    picks = {"port": _picks_around(surface, offset, 12), "starboard": _picks_around(surface, offset, 13)}
    for side in followed_surfaces(picks, surface, spacing).values():
        np.testing.assert_array_equal(side, surface)


# benchmarks/surface_echo.py's --sonar speckled-40m: K-distributed speckle, a mixture scattering law,
# a 40 log r gain and a strong surface-bounced copy; its seabed's near-nadir echo fades before the
# band behind it (a sonar deeper than its altitude) lifts the ping again.
SPECKLED_40M = dict(range_m=40.0, samples=1500, apron_m=20.0, scattering_law="mixture", speckle="k_distributed",
                    tvg_law="40log", multipath=0.3)


def test_a_seabed_before_the_surface_range_keeps_its_picks_on_another_sonar(tmp_path: Path) -> None:
    # Measured: path 0.011 m, per-ping 0.011 m, 0.0 % off (0.366 m and 0.570 m too deep when the
    # surface range followed the seabed and the band behind it was taken for the seabed).
    swath, true_altitude = _towed_line(tmp_path, 3.0, 2.3, seed=1, **SPECKLED_40M)
    for method in ("path", "ping"):
        median, off = _errors(swath, true_altitude, method=method)
        assert median < 0.05 and off <= 0.01, method


def test_a_calm_sea_band_stays_where_it_was_recorded() -> None:
    pings = 600
    surface, spacing = np.full(pings, 1.0), np.full(pings, 0.03)
    picks = {"port": _picks_around(surface, np.zeros(pings), 8), "starboard": _picks_around(surface, np.zeros(pings), 9)}
    for side in followed_surfaces(picks, surface, spacing).values():
        assert np.max(np.abs(side - surface)) < 0.03


def test_surface_echo_at_sea_state_4_is_rejected(tmp_path: Path) -> None:
    # Sonar 2 m deep, 5.1-6.0 m above the seabed, sea state 4 (seed 13): without the check the path
    # tracker takes the band in 21.9 % of pings; with it, 0.014 m and 2.4 % off. A boulder under
    # the track for about 30 pings stays smoothed over (the 2.4 %, see docs/sparse.md).
    swath, true_altitude = _towed_line(tmp_path, 2.0, 6.0, seed=13, sea_state=4.0)
    median, off = _errors(swath, true_altitude)
    assert median < 0.05 and off <= 0.03


@pytest.mark.parametrize("sonar_depth, altitude, seed, sea_state, method, off_max", [
    # A sonar 2 m deep over a seabed at the surface range, sea state 4: the troughs bring the band
    # 0.4-0.9 m nearer; measured on the seabed's own first picks, its profile dimmed the seabed
    # behind the troughs' band, and those first picks outvoted the new ones (18.2 % of pings off).
    (2.0, 2.0, 5, 4.0, "ping", 0.01),
    # Sea state 5, sonar 3 m deep: 9.2 % off, the troughs' band divided by the crests' profile.
    # Measured 0.5 %, and 1.4 % since the path tracker's two-class test up to the pick: 14 pings
    # (538-551) where both sides pick a crest's band 0.2-1.2 m beyond the recorded depth.
    (3.0, 4.0, 14, 5.0, "path", 0.02),
])
def test_the_band_nearer_than_the_recorded_depth_at_a_trough_is_rejected(tmp_path: Path, sonar_depth: float,
                                                                          altitude: float, seed: int,
                                                                          sea_state: float, method: str,
                                                                          off_max: float) -> None:
    swath, true_altitude = _towed_line(tmp_path, sonar_depth, altitude, seed=seed, sea_state=sea_state)
    median, off = _errors(swath, true_altitude, method=method)
    assert median < 0.05 and off <= off_max


def test_surface_echo_under_waves_of_a_few_seconds_is_rejected(tmp_path: Path) -> None:
    # Sea state 4 (6.8 s waves, RMS 0.47 m), seed 5. Sonar 3 m deep, 6 m above the seabed: with
    # the surface range followed over 65 pings (2.9 s), the crests' band stood (path 31.8 %, per-ping
    # 34.3 % of pings off; measured before follow_pings); over 9 pings, 0.1 % and 0.0 %.
    swath, true_altitude = _towed_line(tmp_path / "a", 3.0, 6.0, sea_state=4.0)
    for method in ("path", "ping"):
        median, off = _errors(swath, true_altitude, method=method)
        assert median < 0.05 and off <= 0.01, method
    # Sonar 2 m deep: the followed reading re-tracks 432 pings against the recorded one's 458 but
    # leaves none of its picks at the band (the recorded one 205), and stands (path: 2.1 % off;
    # by re-picks alone, 19.6 %).
    swath, true_altitude = _towed_line(tmp_path / "b", 2.0, 6.0, sea_state=4.0)
    median, off = _errors(swath, true_altitude)
    assert median < 0.05 and off <= 0.03


def test_a_seabed_a_metre_behind_the_recorded_depth_with_no_echo_stands(tmp_path: Path) -> None:
    # Sonar 3 m deep, 3.9-4.1 m above the seabed, no surface echo (seed 5): the first picks lie a
    # metre behind the surface range all along, so the surface range is looked for there; the
    # seabed's own onset, divided out as if it were the band, is still rising where the re-track
    # then picks 0.2 m further in, and that is no seabed behind a band (without the test of the
    # onset: median 0.244 m).
    swath, true_altitude = _towed_line(tmp_path, 3.0, 4.0, surface_echo=0.0)
    median, off = _errors(swath, true_altitude)
    assert median < 0.03 and off <= 0.01


def test_the_water_columns_noise_picks_lead_no_band(tmp_path: Path) -> None:
    # benchmarks/nadir_noise.py's hardest row: a hull-mounted sonar 0.5 m deep, noise at 0.4 of the
    # seabed return. The per-ping tracker's early picks in the water column cluster just after its
    # blanking, and a range that followed them alone no longer re-tracked the seabed behind
    # (measured at d0f6612: 95 % 5.9 m); the reading at the recorded depth re-tracks more and
    # stands (0.312 m at f33583c, 0.276 m now).
    settings, _ = resolve_settings("tiny", {"noise_level": 0.4, "looks": 1.0, "beam_tilt_deg": 30.0,
                                            "beam_width_deg": 60.0, "altimeter_dropout": 0.0}, seed=3)
    survey = simulate_survey(settings, tmp_path, seed=3)
    errors = []
    for npz, truth_path in zip(survey.lines_npz, survey.truth):
        swath, truth = load_swath(npz), load_truth(truth_path)
        errors.append(track_bottom(swath, TrackerSettings(method="ping")).altitude_m
                      - (truth["nadir_depth_m"] - swath.sensor_depth_m))
    error = np.abs(np.concatenate(errors))
    assert np.isfinite(error).mean() > 0.99 and np.nanpercentile(error, 95) < 0.5


def test_no_recorded_depth_at_all_changes_nothing() -> None:
    # surface_m None (the caller knows no depth): both sides left as picked, and said so.
    rng = np.random.default_rng(0)
    images = {side: rng.integers(0, 50, (200, 300)).astype(np.uint16) for side in ("port", "starboard")}
    picks = {side: np.full(200, 3.0) for side in images}
    out, findings = reject_surface_echo_on_sides(images, picks, None, np.full(200, 0.03),
                                                 lambda image, start, earliest: np.full(200, np.nan), 5, 1.0)
    for side in images:
        np.testing.assert_array_equal(out[side], picks[side])
        assert findings[side].expected_m is None and "not checked" in findings[side].describe()


def test_a_short_water_column_before_a_speckled_seabed_is_tracked(tmp_path: Path) -> None:
    # Another sonar: 40 m range in 1,500 samples, K-distributed speckle, a mixture scattering law,
    # a 40 log r gain, a bright surface echo (0.8) and a strong multipath copy (0.3); sonar 1.5 m
    # deep, 2.4 m above the seabed. The whole ping's classes are bright and dim seabed, and the path
    # tracker left 58 pings in a row without a pick, too many to bridge: 9.0 % of pings off (the
    # two-class test up to the pick, seabed_path.two_classes_up_to).
    swath, true_altitude = _towed_line(tmp_path, 1.5, 2.5, surface_echo=0.8, seed=32, range_m=40.0, samples=1500,
                                       apron_m=20.0, scattering_law="mixture", speckle="k_distributed", tvg_law="40log",
                                       multipath=0.3)
    median, off = _errors(swath, true_altitude)
    assert median < 0.05 and off < 0.01  # measured 0.020 m, 0.0 %


def test_a_far_range_as_dark_as_the_water_does_not_draw_the_path_past_the_seabed(tmp_path: Path) -> None:
    # A 50 m range in 2,048 samples, sonar 1 m deep, 2 m above the seabed (as on the recording in
    # issue #17): the seabed is bright for 4 m and then darker than the path tracker's threshold
    # for most of 45 m, which outweighed the seabed's onset and drew the path to the ping's end:
    # no pick in 99 % of the pings (seabed_path.first_bright_stretch_end).
    swath, true_altitude = _towed_line(tmp_path, 1.0, 2.0, seed=20, range_m=50.0, samples=2048, apron_m=20.0)
    median, off = _errors(swath, true_altitude)
    assert median < 0.05 and off < 0.01  # measured 0.019 m, 0.0 %


def test_a_crests_band_between_seabed_picks_is_re_tracked_at_sea_state_4(tmp_path: Path) -> None:
    # Sonar 2 m deep over 6 m at sea state 4: where a crest's band is picked for a few dozen pings
    # between picks of the seabed, the pings around them hold the band's onset a little before the
    # range followed there, undivided; the re-track's path stayed in the band through them, and the
    # band's picks stood (4.2 % of pings off). The re-track picks nothing before the surface range.
    swath, true_altitude = _towed_line(tmp_path, 2.0, 6.0, seed=16, sea_state=4.0)
    median, off = _errors(swath, true_altitude)
    assert median < 0.05 and off < 0.01  # measured 0.019 m, 0.0 %


def test_an_excursion_into_a_crests_band_is_dropped_and_a_boulder_is_not() -> None:
    from sssbathy.sparse.surface_echo import without_band_excursions

    pings, spacing = 600, np.full(600, 0.03)
    surface = np.full(pings, 2.0)
    picks = np.full(pings, 6.0)
    picks[100:104] = [5.8, 4.4, np.nan, 3.6]  # on the way to a crest's band 0.8 m beyond the recorded depth
    picks[104:124] = 2.8
    picks[124:128] = [np.nan, 3.9, 5.2, 5.8]
    picks[300:320] = 5.2  # a boulder 0.8 m high, its top beyond the band's reach: not an excursion
    picks[400:470] = 2.8  # 70 pings in the band: too long to be bridged, left to the along-track checks
    out = without_band_excursions(picks, surface, spacing, max_gap_pings=50)
    # From the first pick more than 0.5 m before the seabed to the last; 5.2 m is within it, 5.8 m not.
    assert np.isnan(out[101:127]).all()
    kept = np.r_[0:101, 127:400, 470:600]
    np.testing.assert_array_equal(out[kept], picks[kept])
    # A seabed 4.1 m down: a crest's band 0.6 m before it is an excursion, a boulder 0.4 m high is not.
    near = np.full(pings, 4.1)
    near[200:220] = 3.5
    near[260:270], near[270:276], near[276:286] = 3.5, 3.65, 3.5  # nearer the seabed at the crest
    near[400:420] = 3.7
    out = without_band_excursions(near, surface, spacing, max_gap_pings=50)
    assert np.isnan(out[200:220]).all() and np.isnan(out[260:286]).all()
    kept = np.r_[0:200, 220:260, 286:600]
    np.testing.assert_array_equal(out[kept], near[kept])
    # A seabed at 2.9 m (within 0.5 m of the surface window) is no clear seabed behind the band: unchanged.
    shallow = np.where(np.arange(pings) % 100 < 20, 2.0, 2.9)
    np.testing.assert_array_equal(without_band_excursions(shallow, surface, spacing, 50), shallow)
    # A sonar 3 m deep over a seabed 2.35 m below it: a trough brings the band 0.85 m before the
    # seabed for 30 pings, in both sides (an excursion, from the first pick that both sides share
    # more than 0.3 m before the seabed to the last). The same picks on one side only are a boulder
    # beside the track, and under a sonar 20 m deep they lie outside the band's reach: both stand.
    trough = np.full(pings, 2.35)
    trough[200:230] = 2.35 - 0.85 * np.sin(np.linspace(0.1, np.pi - 0.1, 30))
    deep = np.full(pings, 3.0)
    out = without_band_excursions(trough, deep, spacing, 50, other_side=trough + 0.05)
    marked = np.flatnonzero(trough < 2.35 - 0.3)
    assert marked[0] > 200 and marked[-1] < 229 and np.isnan(out[marked[0]:marked[-1] + 1]).all()
    kept = np.r_[0:marked[0], marked[-1] + 1:600]
    np.testing.assert_array_equal(out[kept], trough[kept])
    seabed = np.full(pings, 2.35)
    np.testing.assert_array_equal(without_band_excursions(trough, deep, spacing, 50, other_side=seabed), trough)
    np.testing.assert_array_equal(without_band_excursions(trough, deep + 17.0, spacing, 50, other_side=trough), trough)
    # A sonar 2 m deep over a seabed 2.37 m below it: a trough brings the band up to 0.75 m before
    # the seabed, within the surface window before the recorded depth (0.5 m), in both sides: an
    # excursion too. On one side only it stands.
    near_surface = np.full(pings, 2.37)
    near_surface[200:230] = 2.37 - 0.75 * np.sin(np.linspace(0.1, np.pi - 0.1, 30))
    assert near_surface.min() > 2.0 - 0.5
    shallow_sonar = np.full(pings, 2.0)
    out = without_band_excursions(near_surface, shallow_sonar, spacing, 50, other_side=near_surface - 0.03)
    marked = np.flatnonzero(near_surface < 2.0)  # before the recorded depth; at it, the band is step 5's
    assert np.isnan(out[marked[0]:marked[-1] + 1]).all() and marked.size >= 20
    kept = np.r_[0:marked[0], marked[-1] + 1:600]
    np.testing.assert_array_equal(out[kept], near_surface[kept])
    np.testing.assert_array_equal(without_band_excursions(near_surface, shallow_sonar, spacing, 50,
                                                          other_side=np.full(pings, 2.37)), near_surface)
    # Without a recorded depth nothing is checked.
    np.testing.assert_array_equal(without_band_excursions(picks, None, spacing, 50), picks)


def test_a_pick_beside_the_other_sides_dropped_excursion_is_dropped_too() -> None:
    from sssbathy.sparse.surface_echo import seabed_along_line, without_picks_beside_excursions

    pings, spacing = 600, np.full(600, 0.03)
    port, starboard = np.full(pings, 3.74), np.full(pings, 3.71)
    starboard[300:330] = np.linspace(2.4, 3.3, 30)  # a crest's band, dropped as an excursion
    port[310:330] = 3.3  # the same band, 0.44 m before port's seabed: less than an excursion
    port[300:310] = 3.6  # 0.14 m before the seabed: within the tolerance, stands
    before = {"port": port, "starboard": starboard}
    after = {"port": port.copy(), "starboard": np.where(np.arange(pings) // 30 == 10, np.nan, starboard)}
    seabeds = {side: seabed_along_line(picks, 50) for side, picks in before.items()}
    out = without_picks_beside_excursions(before, after, spacing, seabeds)
    near = np.abs(port - starboard) <= 0.3  # port's picks within the tolerance of starboard's dropped ones
    assert np.isnan(out["port"][310:330][near[310:330]]).all() and near[310:330].sum() >= 5
    kept = np.r_[0:310, 330:600]
    np.testing.assert_array_equal(out["port"][kept], port[kept])
    np.testing.assert_array_equal(out["port"][310:330][~near[310:330]], port[310:330][~near[310:330]])
    np.testing.assert_array_equal(out["starboard"], after["starboard"])


def test_a_band_both_sides_share_is_dropped_for_up_to_the_longest_shared_run() -> None:
    from sssbathy.sparse.surface_echo import without_band_excursions

    # A sonar 3 m deep over a seabed 2.35 m below it: a trough brings the band up to 0.85 m before
    # the seabed for 80 pings, longer than a bridged gap (50 pings).
    pings, spacing, deep = 900, np.full(900, 0.03), np.full(900, 3.0)
    trough = np.full(pings, 2.35)
    trough[400:480] = 2.35 - 0.85 * np.sin(np.linspace(0.05, np.pi - 0.05, 80))
    marked = np.flatnonzero(trough < 2.35 - 0.3)
    assert marked.size > 50
    # Where both sides hear it, it is dropped up to the longest shared run (101 pings) ...
    out = without_band_excursions(trough, deep, spacing, 50, other_side=trough + 0.05, longest_shared_pings=101)
    assert np.isnan(out[marked[0]:marked[-1] + 1]).all()
    kept = np.r_[0:marked[0], marked[-1] + 1:pings]
    np.testing.assert_array_equal(out[kept], trough[kept])
    # ... but not beyond it, nor without that limit, nor where the other side sees the seabed there.
    np.testing.assert_array_equal(without_band_excursions(trough, deep, spacing, 50, other_side=trough + 0.05,
                                                          longest_shared_pings=60), trough)
    np.testing.assert_array_equal(without_band_excursions(trough, deep, spacing, 50, other_side=trough + 0.05), trough)
    np.testing.assert_array_equal(without_band_excursions(trough, deep, spacing, 50, other_side=np.full(pings, 2.35),
                                                          longest_shared_pings=101), trough)


def test_the_longest_shared_run_is_four_and_a_half_seconds_of_pings() -> None:
    from sssbathy.sparse.surface_echo import longest_shared_run_pings

    assert longest_shared_run_pings(np.arange(1000) / 22.5, 50) == 101
    assert longest_shared_run_pings(np.arange(1000) / 5.0, 50) == 50  # never shorter than a bridged gap
    assert longest_shared_run_pings(None, 50) == 50
    assert longest_shared_run_pings(np.zeros(1000), 40) == 40  # no increasing ping times


@pytest.mark.parametrize("method", ["path", "ping"])
def test_a_troughs_band_longer_than_a_bridged_gap_is_dropped_and_bridged(tmp_path: Path, method: str) -> None:
    # Sonar 3 m deep, 2.5 m above the seabed at sea state 5 (seed 3): starboard holds a trough's
    # band up to 0.75 m before the seabed for some 80 pings (3.6 s), port for two stretches within
    # them. Measured before such runs were dropped beyond 50 pings: 4.9 % of pings off (path),
    # 18.3 % (per-ping).
    swath, true_altitude = _towed_line(tmp_path, 3.0, 2.4, seed=3, sea_state=5.0)
    track = track_bottom(swath, TrackerSettings(method=method))
    error = track.altitude_m - true_altitude
    assert np.nanmedian(np.abs(error)) < 0.05 and _share_off(error) < 0.01  # measured 0.020 m, 0.0 % both
    # The bridged pings are 0.16-0.19 m off in RMS, mostly their ends' error; their sigma says so.
    # Measured: RMS of error over sigma 0.88 (path) and 0.87 (per-ping), largest 1.23 and 1.17; with
    # the bin size, sides and scatter alone 7.0 and 4.7, largest 14.8 and 11.1.
    z = error / track.sigma_m
    bridged = z[track.bridged]
    assert bridged.size >= 50 and np.sqrt(np.mean(bridged**2)) < 1.5 and np.abs(bridged).max() < 2.5
    # So do the picked pings within 50 of them, some of them on their way into the band. Measured:
    # RMS 0.62 and 0.54, largest 1.41 and 1.96; without their offsets from the line 3.2 and 1.6,
    # largest 16.4 and 11.1.
    unpicked = track.bridged | np.isnan(track.altitude_m)
    beside = z[~unpicked & (np.convolve(unpicked, np.ones(101), mode="same") > 0)]
    assert beside.size >= 100 and np.sqrt(np.mean(beside**2)) < 1.2 and np.abs(beside).max() < 3.0


@pytest.mark.parametrize("method", ["path", "ping"])
def test_a_troughs_band_before_the_seabed_of_a_sonar_deeper_than_its_altitude_is_dropped(tmp_path: Path,
                                                                                        method: str) -> None:
    # Sonar 3 m deep, 2.7 m above the seabed at sea state 4 (seed 4): the troughs bring the band
    # 0.5-0.7 m before the seabed, in both sides, for up to 25 pings at a time, outside the recorded
    # depth's window. Measured before surface_echo.without_band_excursions took troughs: 5.8 % of
    # pings off (path), 8.9 % (per-ping).
    swath, true_altitude = _towed_line(tmp_path, 3.0, 2.4, seed=4, sea_state=4.0)
    median, off = _errors(swath, true_altitude, method=method)
    assert median < 0.05 and off < 0.01  # measured 0.014 and 0.015 m, 0.0 % both


def test_a_crests_band_picked_for_a_second_between_seabed_picks_is_dropped(tmp_path: Path) -> None:
    # Sonar 2 m deep over 6 m at sea state 4, seed 23: a crest brings the band before the seabed in
    # both sides for a second or so, too few picks for the follower, outside the recorded depth's
    # window: 4.7 % of pings off without surface_echo.without_band_excursions.
    swath, true_altitude = _towed_line(tmp_path, 2.0, 6.0, seed=23, sea_state=4.0)
    median, off = _errors(swath, true_altitude)
    assert median < 0.05 and off < 0.01  # measured 0.015 m, 0.0 %


@pytest.mark.parametrize("seed", [24, 23])
def test_a_crests_band_just_before_the_seabed_is_dropped(tmp_path: Path, seed: int) -> None:
    # Sonar 2 m deep over 4 m at sea state 5: the crests bring the band to 0.5-1 m before the
    # seabed, in both sides, for a second or so. Seed 24: 2.7 % of pings off where an excursion had
    # to come more than 1 m before the seabed (surface_echo.EXCURSION_M); seed 23: 1.3 % where it
    # ended at the crest, whose picks lay 0.5 m before the seabed, nearer than on the way there.
    swath, true_altitude = _towed_line(tmp_path, 2.0, 4.0, seed=seed, sea_state=5.0)
    median, off = _errors(swath, true_altitude)
    assert median < 0.05 and off < 0.01  # measured 0.014 and 0.011 m, 0.0 % both
