"""Simulated surveys: files readable by pyxtf and readers.xtf, reproducible, terrain aligned, drape agrees."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest
import pyxtf
import rasterio

from sssbathy.drape import SEABED, drape_line
from sssbathy.formats.npz import load_swath
from sssbathy.raster import Raster
from sssbathy.readers.xtf import XtfOptions, XtfReader
from sssbathy.sim.settings import resolve_settings
from sssbathy.sim.simulate import load_truth, simulate_survey
from sssbathy.stages.base import RunContext

EXACT_NAV = {"nav_offset_m": 0.0, "nav_walk": 0.0, "nav_noise_m": 0.0, "heading_noise_deg": 0.0}


@pytest.fixture(scope="module")
def survey(tmp_path_factory: pytest.TempPathFactory):
    settings, _ = resolve_settings("tiny", {"lines": 1, "crossing_lines": 1, **EXACT_NAV}, seed=4)
    return simulate_survey(settings, tmp_path_factory.mktemp("sim"), seed=4)


def test_xtf_opens_with_pyxtf_alone(survey) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        header, packets = pyxtf.xtf_read(str(survey.lines_xtf[0]))
    pings = packets[pyxtf.XTFHeaderType.sonar]
    swath = load_swath(survey.lines_npz[0])
    assert header.NavUnits == 3 and len(pings) == swath.n_pings
    np.testing.assert_array_equal(pings[5].data[1], swath.starboard[5])
    np.testing.assert_array_equal(pings[5].data[0][::-1], swath.port[5])


def test_xtf_reads_back_like_the_npz(survey) -> None:
    reader = XtfReader(XtfOptions(paths=["x"], interpolate_held_nav=False), RunContext(crs=None))
    from_xtf = reader.read(survey.lines_xtf[0]).to_crs(survey.crs)
    from_npz = load_swath(survey.lines_npz[0])
    np.testing.assert_array_equal(from_xtf.port, from_npz.port)
    np.testing.assert_allclose(from_xtf.x, from_npz.x, atol=0.01)  # lon/lat stored as double degrees
    np.testing.assert_allclose(from_xtf.heading_deg, from_npz.heading_deg, atol=1e-3)  # float32 in XTF
    np.testing.assert_allclose(from_xtf.time_s, from_npz.time_s, atol=0.006)  # XTF keeps hundredths of a second
    np.testing.assert_allclose(from_xtf.slant_range_m, 20.0, atol=1e-4)


def test_terrain_has_crs_and_covers_the_swaths(survey) -> None:
    with rasterio.open(survey.terrain_path) as src:
        assert src.crs.to_epsg() == 32632  # 11.8 E lies in UTM zone 32
        bounds = src.bounds
    for path in survey.lines_npz:
        s = load_swath(path)
        assert bounds.left < s.x.min() and s.x.max() < bounds.right
        assert bounds.bottom < s.y.min() and s.y.max() < bounds.top
    manifest = json.loads(survey.manifest_path.read_text())
    assert manifest["seed"] == 4 and manifest["crs"] == "EPSG:32632" and manifest["sonar"]["range_m"] == 20.0


def test_same_seed_same_survey(survey, tmp_path: Path) -> None:
    settings, _ = resolve_settings("tiny", {"lines": 1, "crossing_lines": 1, **EXACT_NAV}, seed=4)
    again = simulate_survey(settings, tmp_path, seed=4)
    assert again.lines_xtf[1].read_bytes() == survey.lines_xtf[1].read_bytes()
    other_settings, _ = resolve_settings("tiny", {"lines": 1, "crossing_lines": 1}, seed=5)
    other = simulate_survey(other_settings, tmp_path / "other", seed=5)
    assert other.lines_xtf[1].read_bytes() != survey.lines_xtf[1].read_bytes()


def test_drape_agrees_with_simulator_truth(survey) -> None:
    terrain = Raster.open(survey.terrain_path)
    errors = []
    for npz, truth_path in zip(survey.lines_npz, survey.truth):
        swath, truth = load_swath(npz), load_truth(truth_path)
        draped = drape_line(swath, terrain)
        for side in ("port", "starboard"):
            both = (draped.code[side] == SEABED) & (truth[f"{side}_code"] == SEABED)
            assert both.mean() > 0.4
            assert np.mean(draped.code[side] == truth[f"{side}_code"]) > 0.98
            errors.append(np.abs(draped.depth_m[side][both] - truth[f"{side}_depth_m"][both]))
    e = np.concatenate(errors)
    assert np.median(e) < 0.005 and np.percentile(e, 95) < 0.03


def test_randomisation_draws_documented_ranges() -> None:
    from sssbathy.sim.settings import RANDOM_FAMILIES, RANDOM_FAMILY_RANGES, RANDOM_PLATFORMS, RANDOM_RANGES

    settings, drawn = resolve_settings("tiny", {"randomize": True, "looks": 3.0}, seed=9)
    assert "looks" not in drawn and settings.looks == 3.0  # explicit settings are kept
    _, drawn_again = resolve_settings("tiny", {"randomize": True, "looks": 3.0}, seed=9)
    assert drawn_again == drawn
    assert drawn.pop("platform") in RANDOM_PLATFORMS and settings.platform in RANDOM_PLATFORMS
    for name, choices in RANDOM_FAMILIES.items():
        assert drawn.pop(name) in choices
    for name, value in drawn.items():
        lo, hi, _ = {**RANDOM_RANGES, **RANDOM_FAMILY_RANGES}[name]
        assert lo <= value <= hi and getattr(settings, name) == value


def test_apron_gives_the_outer_lines_seabed_to_the_end_of_their_range(tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    """Without an apron the outer lines' far range runs off the terrain; with one it sees seabed, and the lines stay put."""
    from sssbathy.sim.sonar import NO_SEABED

    # Two lines 10 m inside the 80 m area, 20 m range: the outer sides reach about 17 m beyond it.
    overrides = {"lines": 2, "line_spacing_m": 60.0, "crossing_lines": 0, **EXACT_NAV}
    plain_settings, _ = resolve_settings("tiny", overrides, seed=6)
    apron_settings, _ = resolve_settings("tiny", {**overrides, "apron_m": 20.0}, seed=6)
    with caplog.at_level("WARNING", logger="sssbathy.sim.simulate"):
        plain = simulate_survey(plain_settings, tmp_path / "plain", seed=6)
    assert "set apron_m to at least 10" in caplog.text  # 10 m of seabed beside the lines, 20 m range
    caplog.clear()
    with caplog.at_level("WARNING", logger="sssbathy.sim.simulate"):
        apron = simulate_survey(apron_settings, tmp_path / "apron", seed=6)
    assert "apron_m" not in caplog.text

    def off_terrain(survey) -> float:
        codes = [load_truth(p)[f"{side}_code"] for p in survey.truth for side in ("port", "starboard")]
        return float(np.mean(np.concatenate([c.ravel() for c in codes]) == NO_SEABED))

    assert off_terrain(plain) > 0.05
    assert off_terrain(apron) == 0.0
    for a, b in zip(plain.lines_npz, apron.lines_npz):  # same area, same lines, not moved by the apron
        s_plain, s_apron = load_swath(a), load_swath(b)
        np.testing.assert_allclose([s_apron.x.min(), s_apron.x.max(), s_apron.y.min(), s_apron.y.max()],
                                   [s_plain.x.min(), s_plain.x.max(), s_plain.y.min(), s_plain.y.max()], atol=3.0)  # heading wander differs
    with rasterio.open(plain.terrain_path) as p, rasterio.open(apron.terrain_path) as q:
        assert q.bounds.left == pytest.approx(p.bounds.left - 20.0) and q.bounds.top == pytest.approx(p.bounds.top + 20.0)
        assert q.width == p.width + 400 and q.height == p.height + 400  # 0.1 m cells
