"""Association of soundings from crossing lines into each line's waterfall."""

from __future__ import annotations

import numpy as np
import pytest

from sssbathy.association import associate, concat_soundings
from sssbathy.formats.npz import load_swath
from sssbathy.sim.settings import resolve_settings
from sssbathy.sim.simulate import load_truth, simulate_survey
from sssbathy.sparse.altimeter import AltimeterOptions, AltimeterSource
from sssbathy.stages.base import RunContext

NAV_ERROR_M = 0.1  # RMS per-line offset used below


@pytest.fixture(scope="module")
def survey(tmp_path_factory: pytest.TempPathFactory):
    overrides = {"lines": 2, "crossing_lines": 2, "nav_offset_m": NAV_ERROR_M, "nav_walk": 0.0, "nav_noise_m": 0.01,
                 "altimeter_noise_m": 0.02, "boulders_per_ha": 0.0}
    settings, _ = resolve_settings("tiny", overrides, seed=8)
    return simulate_survey(settings, tmp_path_factory.mktemp("assoc"), seed=8)


def test_associated_depths_match_terrain_within_navigation_error(survey) -> None:
    swaths = [load_swath(p) for p in survey.lines_npz]
    source = AltimeterSource(AltimeterOptions(), RunContext(crs=swaths[0].crs))
    soundings = concat_soundings([source.soundings(s) for s in swaths])
    total_cross = 0
    for swath, truth_path in zip(swaths, survey.truth):
        truth = load_truth(truth_path)
        image = associate(swath, soundings)
        assert image.count > 0
        for side in ("port", "starboard"):
            mask = getattr(image, f"{side}_mask")
            true_dz = truth[f"{side}_depth_m"] - swath.sensor_depth_m[:, None]
            ok = mask & np.isfinite(true_dz)
            err = np.abs(getattr(image, side)[ok] - true_dz[ok])
            # Relief is gentle (slopes < ~0.1), so a position error of a few tenths of a metre
            # moves the depth by centimetres; add the altimeter noise.
            assert np.median(err) < 0.05
            assert np.percentile(err, 95) < 0.15
            r = (np.arange(swath.n_samples) + 0.5) * swath.sample_spacing_m[0]
            total_cross += int(mask[:, r > 1.2 * np.nanmax(swath.altitude_m)].sum())
    assert total_cross > 200  # soundings of the crossing lines land mid-swath, not only at nadir


def test_no_soundings_gives_empty_image(survey) -> None:
    swath = load_swath(survey.lines_npz[0])
    image = associate(swath, concat_soundings([]))
    assert image.count == 0 and not image.port_mask.any()
