"""sparse.nadir: bottom tracking against the real recorded altitude and against simulated truth."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sssbathy.formats.npz import load_swath
from sssbathy.sim.settings import resolve_settings
from sssbathy.sim.simulate import load_truth, simulate_survey
from sssbathy.sparse.bottom_track import BottomTrack, TrackerSettings, track_bottom
from sssbathy.sparse.nadir import NadirOptions, NadirSource, compare_with_recorded, describe_track
from sssbathy.stages.base import RunContext
from sssbathy.formats import read_swath


@pytest.fixture(scope="module")
def scotsman(request: pytest.FixtureRequest):
    from tests.conftest import EXAMPLE_XTF, SHARED_XTF

    path = SHARED_XTF / "scotsman-iver2.xtf"
    swath = read_swath(path if path.is_file() else EXAMPLE_XTF)
    recorded = swath.altitude_m.copy()
    swath.altitude_m[:] = np.nan  # the tracker must not see the recorded altitude
    return swath, recorded


def test_follows_the_recorded_altitude_on_the_real_file(scotsman) -> None:
    swath, recorded = scotsman
    track = track_bottom(swath)
    assert np.isfinite(track.altitude_m).all()  # every ping tracked
    agreement = compare_with_recorded(track.altitude_m, recorded)
    # The shape follows the altimeter closely ...
    assert agreement["correlation"] >= 0.99
    # ... but with the first echo assumed straight down it sits 0.6 m deeper: this sonar's first
    # echo starts about 64 deg below horizontal (docs/sparse.md).
    assert 0.4 < agreement["bias_m"] < 0.9


def test_with_the_sonars_beam_edge(scotsman) -> None:
    swath, recorded = scotsman
    source = NadirSource(NadirOptions(beam_edge_depression_deg=65.7), RunContext(crs=swath.crs))
    soundings = source.soundings(swath)
    assert soundings.count == swath.n_pings
    agreement = compare_with_recorded(soundings.nadir_depth_m - swath.sensor_depth_m, recorded)
    assert agreement["median_abs_m"] <= 0.20
    assert agreement["correlation"] >= 0.98
    assert np.all(soundings.sigma_m > 0) and np.median(soundings.sigma_m) < 0.1


def test_an_even_median_window_is_accepted(scotsman) -> None:
    # median_pings is a stage option (at least 3); an even one made the running median one value
    # longer than the line, and the tracker failed on the shapes (measured at f8e12a4 with 16).
    swath, recorded = scotsman
    track = track_bottom(swath, TrackerSettings(median_pings=16))
    assert track.altitude_m.shape == (swath.n_pings,)
    assert compare_with_recorded(track.altitude_m, recorded)["correlation"] >= 0.99


def test_agrees_with_simulated_truth(tmp_path: Path) -> None:
    settings, _ = resolve_settings("tiny", {"beam_tilt_deg": 30.0, "beam_width_deg": 60.0, "noise_level": 0.05}, seed=3)
    survey = simulate_survey(settings, tmp_path, seed=3)
    # A clean echo from a beam that reaches nadir. The per-ping tracker's half-rise pick is the
    # more precise here (3 cm); the path tracker's threshold crossing, on intensities smoothed over
    # a few pings and samples, lies about 8 cm early (benchmarks/nadir_noise.py, lowest noise rows).
    for npz, truth_path in zip(survey.lines_npz, survey.truth):
        swath, truth = load_swath(npz), load_truth(truth_path)
        true_altitude = truth["nadir_depth_m"] - swath.sensor_depth_m
        for method, tolerance in (("path", 0.10), ("ping", 0.06)):
            error = track_bottom(swath, TrackerSettings(method=method)).altitude_m - true_altitude
            assert np.isfinite(error).mean() > 0.99
            assert np.nanmedian(np.abs(error)) < tolerance, method


def test_logs_agreement_when_an_altimeter_is_present(scotsman, caplog: pytest.LogCaptureFixture) -> None:
    import logging

    swath, recorded = scotsman
    swath = swath.subset(np.arange(swath.n_pings))
    swath.altitude_m = recorded
    with caplog.at_level(logging.INFO):
        NadirSource(NadirOptions(), RunContext(crs=swath.crs)).soundings(swath)
    assert "bottom track vs recorded altitude over 460 pings" in caplog.text
    assert "460 of 460 pings tracked, 0 of them bridged or held" in caplog.text


def test_the_track_is_described_with_its_bridged_pings_and_sigma() -> None:
    altitude = np.array([np.nan, 3.0, 3.0, 3.1, 3.1, 3.2, 3.2, 3.2, 3.3, np.nan])
    sigma = np.array([np.nan, 0.02, 0.10, 0.20, 0.02, 0.30, 0.40, 0.30, 0.02, np.nan])
    bridged = np.array([False, False, True, True, False, True, True, True, False, False])
    nothing = np.full(10, np.nan)
    track = BottomTrack(altitude, sigma, altitude, nothing, nothing, bridged)
    assert describe_track(track) == ("8 of 10 pings tracked, 5 of them bridged or held (longest run 3 pings); "
                                     "sigma median 0.150 m, largest 0.400 m")
    assert describe_track(BottomTrack(nothing, nothing, nothing, nothing, nothing, np.zeros(10, bool))) == (
        "no ping tracked of 10")
