"""sparse.dvl, sparse.none, and sparse.degraded (fraction of lines, noise, bias)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sssbathy.errors import DataError
from sssbathy.formats.npz import load_swath
from sssbathy.raster import Raster
from sssbathy.sim.settings import resolve_settings
from sssbathy.sim.simulate import simulate_survey
from sssbathy.sparse.altimeter import AltimeterOptions, AltimeterSource
from sssbathy.sparse.base import SparseOptions
from sssbathy.sparse.degraded import DegradedOptions, DegradedSource
from sssbathy.sparse.dvl import DvlOptions, DvlSource, beam_directions
from sssbathy.sparse.none import NoSparseSource
from sssbathy.stages.base import RunContext
from tests.helpers import flat_swath

CTX = RunContext(crs=None)
DVL_NOISE = 0.02


@pytest.fixture(scope="module")
def dvl_survey(tmp_path_factory: pytest.TempPathFactory):
    exact = {"nav_offset_m": 0.0, "nav_walk": 0.0, "nav_noise_m": 0.0, "heading_noise_deg": 0.0}
    settings, _ = resolve_settings("tiny", {"dvl": True, "dvl_noise_m": DVL_NOISE, "lines": 1, "crossing_lines": 0, **exact}, seed=6)
    return simulate_survey(settings, tmp_path_factory.mktemp("dvl"), seed=6)


def test_dvl_soundings_lie_on_the_terrain(dvl_survey) -> None:
    swath = load_swath(dvl_survey.lines_npz[0])
    soundings = DvlSource(DvlOptions(), CTX).soundings(swath)
    assert soundings.count == 4 * swath.n_pings
    terrain = Raster.open(dvl_survey.terrain_path)
    error = soundings.depth_m - terrain.sample(soundings.x, soundings.y)
    # A range error e moves the point by e along a 30 deg beam: depth error e cos(30), plus the
    # horizontal shift times the local slope; 4 sigma of the range noise bounds nearly all.
    assert np.nanpercentile(np.abs(error), 99) < 4 * DVL_NOISE
    assert abs(np.nanmedian(error)) < 0.01
    # Beams spread around the vehicle: about altitude x tan(30 deg) from the sonar.
    offset = np.hypot(soundings.x - swath.x[soundings.ping], soundings.y - swath.y[soundings.ping])
    np.testing.assert_allclose(np.median(offset), np.nanmedian(swath.altitude_m) * np.tan(np.radians(30)), rtol=0.1)


def test_beam_directions_level_and_pitched() -> None:
    d = beam_directions(np.array([0.0]), np.array([0.0]), np.array([0.0]), 30.0, 45.0)[0]
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0)
    np.testing.assert_allclose(d[:, 2], np.cos(np.radians(30)))
    np.testing.assert_allclose(d[0, :2], np.sin(np.radians(30)) * np.array([np.sin(np.radians(45)), np.cos(np.radians(45))]))
    nose_up = beam_directions(np.array([0.0]), np.array([10.0]), np.array([0.0]), 30.0, 0.0)[0]
    assert nose_up[0, 2] == pytest.approx(np.cos(np.radians(40)))  # forward beam tilts up, 40 deg from vertical
    assert nose_up[2, 2] == pytest.approx(np.cos(np.radians(20)))  # aft beam tilts down


def test_dvl_needs_ranges() -> None:
    with pytest.raises(DataError, match="carries no DVL beam ranges"):
        DvlSource(DvlOptions(), CTX).soundings(flat_swath())


def test_none_gives_nothing() -> None:
    s = NoSparseSource(SparseOptions(), CTX).soundings(flat_swath(pings=7))
    assert s.count == 0 and np.isnan(s.nadir_depth_m).all() and s.nadir_depth_m.size == 7


def _degraded(**options) -> DegradedSource:
    return DegradedSource(DegradedOptions(**options), CTX)


def test_fraction_chooses_lines_reproducibly() -> None:
    paths = [Path(f"line_{i:02d}.xtf") for i in range(10)]
    picks = {}
    for fraction in (1.0, 0.5, 0.3, 0.0):
        picks[fraction] = set(_degraded(fraction=fraction, seed=3).select_lines(paths))
        assert len(picks[fraction]) == round(10 * fraction)
        assert set(_degraded(fraction=fraction, seed=3).select_lines(list(reversed(paths)))) == picks[fraction]
    assert picks[0.3] <= picks[0.5] <= picks[1.0]  # nested: fewer lines are a subset of more
    src = _degraded(fraction=0.5, seed=3)
    src.select_lines(paths)
    for path in paths:
        s = src.soundings(flat_swath(pings=5, source=str(path)))
        assert (s.count > 0) == (path in picks[0.5]) and s.source == "sparse.altimeter"


@pytest.mark.parametrize("lines, fraction, kept", [
    (6, 0.5, ["line_000.npz", "line_003.npz", "line_005.npz"]),
    (6, 0.3, ["line_000.npz", "line_005.npz"]),
    (8, 0.5, ["line_000.npz", "line_002.npz", "line_003.npz", "line_005.npz"]),
    (8, 0.3, ["line_000.npz", "line_005.npz"]),
])
def test_the_ablation_keeps_the_lines_its_results_were_made_with(lines: int, fraction: float, kept: list[str]) -> None:
    """The ablation's surveys (6 lines for D1 and D2, 8 for D3) with its seed 1: the lines that the
    altimeter's former ``fraction`` option chose (recorded at c5affb7), so its tables stand."""
    paths = [Path("lines") / f"line_{i:03d}.npz" for i in range(lines)]
    assert sorted(p.name for p in _degraded(fraction=fraction, seed=1).select_lines(paths)) == kept


def test_noise_and_bias_injection() -> None:
    swath = flat_swath(pings=2000, altitude_m=10.0, sensor_depth_m=5.0)
    clean = AltimeterSource(AltimeterOptions(), CTX).soundings(swath)
    noisy = _degraded(noise_m=0.3, bias_m=0.5, seed=1).soundings(swath)
    diff = noisy.depth_m - clean.depth_m
    assert np.mean(diff) == pytest.approx(0.5, abs=0.03)
    assert np.std(diff) == pytest.approx(0.3, rel=0.1)
    np.testing.assert_allclose(noisy.sigma_m, np.hypot(0.1, 0.3))
    np.testing.assert_array_equal(_degraded(noise_m=0.3, bias_m=0.5, seed=1).soundings(swath).depth_m, noisy.depth_m)
    # The values the former noise_m / bias_m options gave for this line (recorded at c5affb7).
    first = _degraded(noise_m=0.3, bias_m=0.5, seed=1).soundings(flat_swath(pings=4, source="line_000.npz"))
    np.testing.assert_allclose(first.depth_m, [15.097652464592759, 15.510041041524184, 15.404126888901985, 16.11264760730214],
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(first.nadir_depth_m, 15.5)


def test_left_out_lines_can_be_bottom_tracked() -> None:
    """``left_out: bottom-track``: a left-out line's soundings are sparse.nadir's (the flat swath's
    random intensities give the tracker little to find, so only the source and the count are checked)."""
    paths = [Path(f"line_{i}.npz") for i in range(4)]
    src = _degraded(fraction=0.5, seed=0, left_out="bottom-track")
    kept = set(src.select_lines(paths))
    for path in paths:
        s = src.soundings(flat_swath(pings=20, source=str(path)))
        assert s.source == ("sparse.altimeter" if path in kept else "sparse.nadir")


def test_source_options_are_validated_with_the_source() -> None:
    from pydantic import ValidationError

    with pytest.raises(ValidationError, match=r"sparse.altimeter option sigma_m: Input should be greater than 0"):
        DegradedOptions(source="sparse.altimeter", source_options={"sigma_m": -1})
    with pytest.raises(ValidationError, match=r"sparse.nadir option trackr: Extra inputs are not permitted"):
        DegradedOptions(source="sparse.nadir", source_options={"trackr": "ping"})
    assert _degraded(source="sparse.nadir", source_options={"tracker": "ping"}).inner.options.tracker == "ping"
