"""The families of image formation: scattering laws, beam patterns, gain laws, speckle; and their draws."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sssbathy.formats.npz import load_swath
from sssbathy.sim.beam_pattern import COSINE_HALF_POWER_U, SINC_HALF_POWER_U, beam_intensity
from sssbathy.sim.receiver import apply_agc, speckle, tvg_gain
from sssbathy.sim.scattering import ScatteringLaw
from sssbathy.sim.settings import RANDOM_FAMILIES, resolve_settings
from sssbathy.sim.simulate import simulate_survey


def test_lambert_is_cos_power_unscaled() -> None:
    cos = np.cos(np.radians([0.0, 30.0, 60.0, 85.0]))
    np.testing.assert_array_equal(ScatteringLaw("lambert", exponent=2.7)(cos), cos**2.7)


def test_lommel_seeliger_is_proportional_to_cos_and_scaled_at_60_deg() -> None:
    law = ScatteringLaw("lommel_seeliger")
    assert law(np.array(np.cos(np.radians(60.0)))) == pytest.approx(0.25)
    assert law(np.array(1.0)) == pytest.approx(0.5)  # 0.25 / cos 60
    assert law(np.array(np.cos(np.radians(80.0)))) == pytest.approx(0.5 * np.cos(np.radians(80.0)))


def test_rough_interface_lobe_and_its_own_grazing_exponent() -> None:
    law = ScatteringLaw("rough_interface", facet_slope_deg=5.0, grazing_exponent=3.0)
    assert law(np.array(np.cos(np.radians(60.0)))) == pytest.approx(0.25)
    # The facet lobe: far brighter at normal incidence than at 60 deg.
    assert law(np.array(1.0)) > 100 * 0.25
    # Towards grazing only the roughness term is left: it goes as sin(grazing)^3 = cos(theta)^3.
    c1, c2 = np.cos(np.radians(75.0)), np.cos(np.radians(85.0))
    assert law(np.array(c1)) / law(np.array(c2)) == pytest.approx((c1 / c2) ** 3, rel=1e-3)


def test_mixture_is_the_weighted_sum() -> None:
    cos = np.cos(np.radians(np.arange(0.0, 90.0, 7.0)))
    mix = ScatteringLaw("mixture", exponent=2.0, facet_slope_deg=6.0, grazing_exponent=1.0, mixture_weight=0.3)(cos)
    rough = ScatteringLaw("rough_interface", facet_slope_deg=6.0, grazing_exponent=1.0)(cos)
    np.testing.assert_allclose(mix, 0.7 * cos**2 + 0.3 * rough)


def test_unknown_law_is_refused() -> None:
    with pytest.raises(ValueError, match="scattering law"):
        ScatteringLaw("chapman")


@pytest.mark.parametrize("pattern", ["gaussian", "sinc", "cosine"])
def test_beam_patterns_are_half_power_at_half_the_width(pattern: str) -> None:
    width = np.radians(50.0)
    assert beam_intensity(pattern, np.array(0.0), width) == pytest.approx(1.0)
    assert beam_intensity(pattern, np.array(width / 2), width) == pytest.approx(0.5, abs=1e-4)
    assert beam_intensity(pattern, np.array(-width / 2), width) == pytest.approx(0.5, abs=1e-4)


def test_sinc_nulls_and_side_lobe() -> None:
    half = np.radians(25.0)
    null = np.pi / SINC_HALF_POWER_U * half
    assert beam_intensity("sinc", np.array(null), 2 * half) == pytest.approx(0.0, abs=1e-12)
    side_lobe = 4.4934 / SINC_HALF_POWER_U * half
    assert 10 * np.log10(beam_intensity("sinc", np.array(side_lobe), 2 * half)) == pytest.approx(-13.26, abs=0.02)


def test_cosine_side_lobe_is_23_db_down() -> None:
    half = np.radians(25.0)
    u = np.linspace(2.0, 6.0, 40001)  # past the first null (u = 3 pi / 2) to beyond the first side lobe
    lobe = beam_intensity("cosine", u / COSINE_HALF_POWER_U * half, 2 * half)
    peak = lobe[u > 3 * np.pi / 2].max()
    assert 10 * np.log10(peak) == pytest.approx(-23.0, abs=0.1)


def test_gain_laws_against_the_matched_one() -> None:
    r = np.array([5.0, 25.0, 50.0])
    matched = tvg_gain("matched", r, 0.1, 50.0)
    np.testing.assert_allclose(tvg_gain("20log", r, 0.1, 50.0) / matched, 25.0 / r)
    np.testing.assert_allclose(tvg_gain("40log", r, 0.1, 50.0) / matched, r / 25.0)
    np.testing.assert_array_equal(tvg_gain("agc", r, 0.1, 50.0), matched)
    with pytest.raises(ValueError, match="TVG law"):
        tvg_gain("30log", r, 0.1, 50.0)


def test_agc_removes_a_range_trend_and_keeps_the_median() -> None:
    ramp = np.tile(np.linspace(1.0, 10.0, 500), (3, 1))
    out = apply_agc(ramp)
    inner = out[:, 50:450]
    assert inner.max() / inner.min() < 1.05
    np.testing.assert_allclose(np.median(out, axis=1), np.median(ramp, axis=1))


def test_k_distributed_speckle_has_its_mean_and_variance() -> None:
    rng = np.random.default_rng(0)
    field = speckle("k_distributed", 2.0, 1.5, (400_000,), rng)
    assert field.mean() == pytest.approx(1.0, abs=0.01)
    assert field.var() == pytest.approx((1 + 1 / 2.0) * (1 + 1 / 1.5) - 1, rel=0.03)


def test_rayleigh_speckle_draws_what_the_simulator_always_drew() -> None:
    a = speckle("rayleigh", 3.0, 2.0, (50,), np.random.default_rng(4))
    np.testing.assert_array_equal(a, np.random.default_rng(4).gamma(3.0, 1 / 3.0, (50,)))


def test_randomize_draws_across_families_and_keeps_overrides() -> None:
    seen: dict[str, set[str]] = {name: set() for name in RANDOM_FAMILIES}
    for seed in range(40):
        _, drawn = resolve_settings("tiny", {"randomize": True}, seed)
        for name in RANDOM_FAMILIES:
            seen[name].add(drawn[name])
    assert all(seen[name] == set(choices) for name, choices in RANDOM_FAMILIES.items())
    settings, drawn = resolve_settings("tiny", {"randomize": True, "speckle": "rayleigh"}, 3)
    assert settings.speckle == "rayleigh" and "speckle" not in drawn
    # An override does not change the other draws.
    _, without = resolve_settings("tiny", {"randomize": True}, 3)
    assert {k: v for k, v in without.items() if k != "speckle"} == drawn


def test_default_settings_keep_the_original_models() -> None:
    settings, _ = resolve_settings("tiny", {}, 0)
    assert (settings.scattering_law, settings.beam_pattern, settings.tvg_law, settings.speckle) == (
        "lambert", "gaussian", "matched", "rayleigh")


def test_a_survey_with_every_other_family_is_simulated(tmp_path: Path) -> None:
    common = dict(lines=1, crossing_lines=0, width_m=40.0, height_m=40.0)
    base, _ = resolve_settings("tiny", common, 1)
    other, _ = resolve_settings("tiny", dict(common, scattering_law="rough_interface", beam_pattern="sinc",
                                             tvg_law="20log", speckle="k_distributed", k_shape=0.7), 1)
    a = load_swath(simulate_survey(base, tmp_path / "a", 1).lines_npz[0])
    b = load_swath(simulate_survey(other, tmp_path / "b", 1).lines_npz[0])
    assert a.port.shape == b.port.shape
    # 20log darkens the far range against the near range.
    def near_far(image: np.ndarray) -> float:
        n = image.shape[1]
        return float(np.mean(image[:, n // 3 : n // 2]) / np.mean(image[:, -n // 6 :]))
    assert near_far(b.port.astype(float)) > 1.3 * near_far(a.port.astype(float))


def test_the_settings_offer_every_model_the_simulator_has() -> None:
    from sssbathy.sim.beam_pattern import BEAM_PATTERNS
    from sssbathy.sim.receiver import SPECKLE_MODELS, TVG_LAWS
    from sssbathy.sim.scattering import SCATTERING_LAWS

    assert RANDOM_FAMILIES == {"scattering_law": SCATTERING_LAWS, "beam_pattern": BEAM_PATTERNS, "tvg_law": TVG_LAWS,
                               "speckle": SPECKLE_MODELS}
