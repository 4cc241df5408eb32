"""Sidescan image formation against hand-computed cases on simple terrains."""

from __future__ import annotations

import numpy as np
import pytest

from sssbathy.sim.scattering import ScatteringLaw
from sssbathy.sim.sonar import SEABED, SHADOW, WATER_COLUMN, SonarSpec, TerrainSampler, absorption_db_per_m, form_line
from sssbathy.sim.survey import Track
from sssbathy.sim.terrain import SAND, Terrain

DEPTH, DRAFT = 12.0, 2.0  # flat seabed at 12 m, sonar 2 m deep: altitude 10 m
ALTITUDE = DEPTH - DRAFT


def _flat(cell: float = 0.05, size: float = 80.0) -> Terrain:
    n = int(size / cell)
    depth = np.full((n, n), DEPTH, dtype=np.float32)
    return Terrain(depth, np.ones((n, n), np.float32), np.full((n, n), SAND, np.uint8), -size / 2, size / 2, cell)


def _track(pings: int = 40) -> Track:
    y = np.linspace(-2.0, 2.0, pings)
    zeros = np.zeros(pings)
    return Track(np.arange(pings) * 0.1, zeros.copy(), y, zeros.copy(), zeros.copy(), zeros.copy(), zeros.copy(), y.copy(), zeros.copy())


QUIET = dict(looks=1e9, noise_level=0.0, tvg_error=0.0, specular_strength=0.0)


def test_flat_seabed_first_return_at_altitude() -> None:
    sonar = SonarSpec(range_m=30.0, samples=300, **QUIET)
    line = form_line(TerrainSampler(_flat()), _track(), np.full(40, DRAFT), sonar, np.random.default_rng(0))
    r = (np.arange(300) + 0.5) * 0.1
    for side in ("port", "starboard"):
        code = line.truth_code[side]
        first_seabed = np.argmax(code == SEABED, axis=1)
        assert np.all(np.abs(r[first_seabed] - ALTITUDE) <= 0.1)  # within one bin of 10 m
        assert np.all(code[:, r < ALTITUDE - 0.1] == WATER_COLUMN)
        image = getattr(line, side).astype(float)
        assert image[:, r < ALTITUDE - 0.1].max() == 0  # no noise asked for: the water column is empty
        np.testing.assert_allclose(line.truth_depth[side][code == SEABED], DEPTH, atol=1e-4)


def test_flat_seabed_intensity_follows_the_scattering_law() -> None:
    # No beam pattern (very wide beam), Lambert-type law cos^n of the incidence angle, TVG
    # removing spreading and absorption: a bin at slant range r collects ground dr * r / a, so
    # I(r) = gain * cos^n(theta) * r / a with cos(theta) = h / r, a = sqrt(r^2 - h^2).
    for exponent in (1.0, 2.0, 3.0):
        sonar = SonarSpec(range_m=30.0, samples=300, beam_width_deg=1e5, scattering=ScatteringLaw(exponent=exponent),
                          gain=1000.0, **QUIET)
        line = form_line(TerrainSampler(_flat()), _track(), np.full(40, DRAFT), sonar, np.random.default_rng(0))
        r = (np.arange(300) + 0.5) * 0.1
        far = r > ALTITUDE + 3.0  # away from the first-return bins where a bin holds few samples
        a = np.sqrt(r[far] ** 2 - ALTITUDE**2)
        expected = 1000.0 * (ALTITUDE / r[far]) ** exponent * r[far] / a
        measured = line.starboard[:, far].mean(axis=0)
        np.testing.assert_allclose(measured, expected, rtol=0.03)
        # Intensity falls as the grazing angle gets shallower.
        assert np.all(np.diff(measured) <= 1.0)  # non-increasing up to one count of quantisation
        assert measured[-1] < 0.5 * measured[0]


def test_box_casts_the_predicted_shadow() -> None:
    terrain = _flat()
    height, near, far = 1.5, 10.0, 12.0  # a ridge 1.5 m high, 10-12 m to starboard (east)
    cols = (np.arange(terrain.shape[1]) + 0.5) * terrain.cell_m + terrain.x0
    terrain.depth_m[:, (cols >= near) & (cols <= far)] = DEPTH - height
    sonar = SonarSpec(range_m=30.0, samples=600, **QUIET)
    line = form_line(TerrainSampler(terrain), _track(), np.full(40, DRAFT), sonar, np.random.default_rng(0))
    r = (np.arange(600) + 0.5) * 0.05
    # The ray over the ridge's far top edge meets the bed at far * h / (h - H): the shadow runs
    # from that edge's slant range to the slant range of that point (ground length 2.12 m).
    shadow_end = far * ALTITUDE / (ALTITUDE - height)
    r_start, r_end = np.hypot(far, ALTITUDE - height), np.hypot(shadow_end, ALTITUDE)
    for k in range(40):
        shadow = line.truth_code["starboard"][k] == SHADOW
        assert r[shadow].min() == pytest.approx(r_start, abs=0.1)
        assert r[shadow].max() == pytest.approx(r_end, abs=0.1)
        assert shadow.sum() == pytest.approx((r_end - r_start) / 0.05, abs=3)  # one unbroken shadow
        assert line.starboard[k][shadow].max() == 0  # nothing comes back from a shadow
    # The port side sees flat seabed only.
    assert not (line.truth_code["port"] == SHADOW).any()


def test_slope_facing_the_sonar_is_brighter() -> None:
    terrain = _flat()
    cols = (np.arange(terrain.shape[1]) + 0.5) * terrain.cell_m + terrain.x0
    rising = np.clip((cols - 15.0) * 0.2, 0, 1.0)  # east of 15 m the bed rises towards... the surface
    terrain.depth_m[:] = (DEPTH - rising)[None, :]  # slope faces the sonar (west-facing, sonar to the west)
    sonar = SonarSpec(range_m=30.0, samples=300, **QUIET)
    flat_line = form_line(TerrainSampler(_flat()), _track(), np.full(40, DRAFT), sonar, np.random.default_rng(0))
    slope_line = form_line(TerrainSampler(terrain), _track(), np.full(40, DRAFT), sonar, np.random.default_rng(0))
    r = (np.arange(300) + 0.5) * 0.1
    on_slope = (r > np.hypot(16.0, ALTITUDE - 0.2)) & (r < np.hypot(19.0, ALTITUDE - 0.8))
    assert slope_line.starboard[:, on_slope].mean() > 1.3 * flat_line.starboard[:, on_slope].mean()
    # Facing away (port side mirrored terrain) would be darker: use the port side of a west-rising bed.
    terrain.depth_m[:] = (DEPTH - rising[::-1] * 0 - np.clip((-cols - 15.0) * -0.2, -1.0, 0))[None, :]
    away = form_line(TerrainSampler(terrain), _track(), np.full(40, DRAFT), sonar, np.random.default_rng(0))
    assert away.port[:, on_slope].mean() < 0.8 * flat_line.port[:, on_slope].mean()


def test_absorption_matches_published_values() -> None:
    # Ainslie & McColm: ~0.1 dB/m at 400 kHz, ~0.03 dB/m at 100 kHz (10 C, 35 psu).
    assert absorption_db_per_m(400_000) == pytest.approx(0.10, rel=0.15)
    assert absorption_db_per_m(100_000) == pytest.approx(0.035, rel=0.2)
