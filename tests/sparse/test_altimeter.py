"""sparse.altimeter: one sounding per ping with a valid altitude, at sensor depth + altitude."""

from __future__ import annotations

import numpy as np

from sssbathy.sparse.altimeter import AltimeterOptions, AltimeterSource
from sssbathy.stages.base import RunContext
from tests.helpers import flat_swath


def test_soundings_at_nadir_with_dropouts() -> None:
    swath = flat_swath(pings=10, altitude_m=8.0, sensor_depth_m=3.0)
    swath.altitude_m[[2, 5]] = [np.nan, 0.05]  # dropout and a below-minimum reading
    source = AltimeterSource(AltimeterOptions(sigma_m=0.2), RunContext(crs=swath.crs))
    s = source.soundings(swath)
    assert s.count == 8
    np.testing.assert_array_equal(s.ping, [0, 1, 3, 4, 6, 7, 8, 9])
    np.testing.assert_allclose(s.depth_m, 11.0)
    np.testing.assert_allclose(s.sigma_m, 0.2)
    np.testing.assert_allclose(s.x, swath.x[s.ping])
    assert np.isnan(s.nadir_depth_m[[2, 5]]).all() and s.nadir_depth_m[0] == 11.0
    assert s.source == "sparse.altimeter"


def test_lines_without_altimeter_can_be_bottom_tracked(tmp_path) -> None:
    import dataclasses

    from sssbathy.formats.npz import load_swath
    from sssbathy.sim.settings import resolve_settings
    from sssbathy.sim.simulate import load_truth, simulate_survey
    from sssbathy.sparse.altimeter import AltimeterOptions, AltimeterSource
    from sssbathy.stages.base import RunContext

    settings, _ = resolve_settings("tiny", {"beam_tilt_deg": 30.0, "beam_width_deg": 60.0, "noise_level": 0.05}, seed=3)
    survey = simulate_survey(settings, tmp_path, seed=3)
    lines = [(load_swath(npz), load_truth(truth)) for npz, truth in zip(survey.lines_npz, survey.truth)]
    context = RunContext(crs=lines[0][0].crs)
    assert len(lines) > 1
    for fill in ("none", "bottom-track"):
        source = AltimeterSource(AltimeterOptions(without_altimeter=fill), context)
        for k, (swath, truth) in enumerate(lines):
            failed = k % 2 == 1  # every other line's altimeter recorded nothing
            if failed:
                swath = dataclasses.replace(swath, altitude_m=np.full(swath.n_pings, np.nan))
            soundings = source.soundings(swath)
            if not failed:
                assert soundings.source == "sparse.altimeter" and soundings.count > 0.9 * swath.n_pings
            elif fill == "none":
                assert soundings.count == 0
            else:
                # The line left without an altimeter is bottom-tracked: its nadir depth against the
                # simulator's true depth under the sonar (path tracker: about 8 cm early here).
                assert soundings.source == "sparse.nadir" and soundings.count > 0.99 * swath.n_pings
                error = soundings.nadir_depth_m - truth["nadir_depth_m"]
                assert np.nanmedian(np.abs(error)) < 0.10
