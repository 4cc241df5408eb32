"""The path bottom tracker: exact dynamic programming, and the first return of a weak, noisy echo."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from sssbathy.formats.npz import load_swath
from sssbathy.sim.settings import resolve_settings
from sssbathy.sim.simulate import load_truth, simulate_survey
from sssbathy.sparse.bottom_track import TrackerSettings, track_bottom
from sssbathy.sparse.seabed_path import best_path, follow_first_return, range_smoothing_samples


def _brute_force(score: np.ndarray, max_step: int, penalty: float) -> tuple[float, tuple[int, ...]]:
    best = (-np.inf, ())
    for path in itertools.product(range(score.shape[1]), repeat=score.shape[0]):
        steps = np.abs(np.diff(path))
        if np.any(steps > max_step):
            continue
        total = score[np.arange(score.shape[0]), path].sum() - penalty * steps.sum()
        best = max(best, (total, path))
    return best


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_best_path_is_the_exact_optimum(seed: int) -> None:
    score = np.random.default_rng(seed).normal(size=(5, 6))
    total, path = _brute_force(score, max_step=2, penalty=0.4)
    found = best_path(score, max_step=2, step_penalty=0.4)
    found_total = score[np.arange(5), found].sum() - 0.4 * np.abs(np.diff(found)).sum()
    assert found_total == pytest.approx(total)
    assert np.all(np.abs(np.diff(found)) <= 2)


def test_one_strong_ping_does_not_pull_the_path_away() -> None:
    score = np.zeros((40, 30))
    score[:, 10] = 1.0  # the seabed, moderately strong in every ping
    score[20, 25] = 5.0  # one ping with a much stronger edge far out
    path = best_path(score, max_step=2, step_penalty=0.5)
    assert np.all(path == 10)


def _weak_echo_side(pings: int, samples: int, first_bin: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Integer counts: a dark noisy water column, then a seabed echo that only ramps up slowly
    (over about 10 m, as under the simulator's default sonar)."""
    bins = np.arange(samples)[None, :]
    past = np.clip(bins - first_bin[:, None], 0, None)
    seabed = np.where(bins >= first_bin[:, None], 1.0 + 30.0 * (1 - np.exp(-past / 200.0)), 0.0)
    counts = rng.poisson(2.0 + seabed)
    counts[:, 300:310] += 300  # a bright patch further out in every ping: a strong later edge
    fish = rng.choice(pings, size=pings // 5, replace=False)
    for k in fish:  # short bright blips in the water column
        at = rng.integers(20, max(21, first_bin[k] - 20))
        counts[k, at : at + 4] += 40
    return counts.astype(np.uint16)


def test_follows_a_weak_echo_through_speckle_blips_and_a_brighter_patch() -> None:
    rng = np.random.default_rng(7)
    pings, samples, spacing = 400, 600, 0.05
    first_bin = np.round(150 + 40 * np.sin(np.arange(pings) / 60.0)).astype(int)
    image = _weak_echo_side(pings, samples, first_bin, rng)
    picks = follow_first_return(image, spacing, blanking_m=0.5, persist_m=1.0, ping_smoothing=5, noise_sigmas=1.0,
                                max_step_m=0.25, step_penalty=0.5)
    error = picks - (first_bin + 0.5) * spacing
    assert np.isfinite(picks).all()
    assert np.median(np.abs(error)) < 0.15  # three bins
    assert np.mean(np.abs(error) > 0.5) < 0.01  # no gross errors
    # The per-ping step detector is what the path replaces: on the same pings it is grossly off
    # in many of them (a blip or the bright patch wins the ping).
    from sssbathy.sparse.bottom_track import pick_side

    per_ping = pick_side(image, np.full(pings, spacing), TrackerSettings(method="ping"))
    assert np.mean(np.abs(per_ping - (first_bin + 0.5) * spacing) > 0.5) > 0.5


def test_a_ping_with_no_seabed_gets_no_pick() -> None:
    rng = np.random.default_rng(3)
    pings, samples = 60, 400
    image = _weak_echo_side(pings, samples, np.full(pings, 120), rng)
    image[30:40] = rng.poisson(2.0, size=(10, samples))  # ten pings of water only (sonar out of range)
    picks = follow_first_return(image, 0.05, blanking_m=0.5, persist_m=1.0, ping_smoothing=5, noise_sigmas=1.0,
                                max_step_m=0.25, step_penalty=0.5)
    # Smoothing over five pings mixes the two pings at each end of the gap with their neighbours.
    assert np.isnan(picks[32:38]).all()
    assert np.isfinite(picks[:28]).all() and np.isfinite(picks[42:]).all()


def test_on_a_simulated_survey_with_strong_noise(tmp_path: Path) -> None:
    # benchmarks/nadir_noise.py's hardest row: noise at 0.4 of the seabed return, single look.
    settings, _ = resolve_settings("tiny", {"noise_level": 0.4, "looks": 1.0, "beam_tilt_deg": 30.0,
                                            "beam_width_deg": 60.0, "altimeter_dropout": 0.0}, seed=3)
    survey = simulate_survey(settings, tmp_path, seed=3)
    errors = {"path": [], "ping": []}
    for npz, truth_path in zip(survey.lines_npz, survey.truth):
        swath, truth = load_swath(npz), load_truth(truth_path)
        true_altitude = truth["nadir_depth_m"] - swath.sensor_depth_m
        for method in errors:
            # The trackers alone: this hull-mounted sonar is 0.5 m deep, and the surface-echo check
            # re-tracks the per-ping detector's early picks in the water column.
            settings = TrackerSettings(method=method, surface_echo=False)
            errors[method].append(track_bottom(swath, settings).altitude_m - true_altitude)
    path, ping = (np.abs(np.concatenate(errors[m])) for m in ("path", "ping"))
    assert np.isfinite(path).mean() > 0.99
    assert np.nanmedian(path) < 0.10 and np.nanpercentile(path, 95) < 0.5
    # The per-ping detector fails grossly in a share of the pings here (docs/sparse.md; measured:
    # median 0.127 m, 95 % 6.6 m).
    assert np.nanpercentile(ping, 95) > 2.0 > 4 * np.nanpercentile(path, 95)


def test_unknown_method_is_refused() -> None:
    with pytest.raises(ValueError, match="must be one of ping, path"):
        TrackerSettings(method="viterbi")


def test_two_class_levels_recover_the_water_and_the_seabed() -> None:
    from sssbathy.sparse.seabed_path import two_class_levels

    rng = np.random.default_rng(5)
    water = rng.normal(2.0, 0.2, size=(20, 300))
    seabed = rng.normal(5.0, 0.5, size=(20, 700))
    values = np.concatenate([water, seabed], axis=1)
    valid = np.ones_like(values, dtype=bool)
    valid[:, :10] = False  # the ring-down is left out
    dark, spread, bright = two_class_levels(values, valid)
    np.testing.assert_allclose(dark, 2.0, atol=0.05)
    np.testing.assert_allclose(spread, 0.2, atol=0.05)
    np.testing.assert_allclose(bright, 5.0, atol=0.1)


def test_range_smoothing_is_three_samples_unless_a_length_is_given() -> None:
    assert range_smoothing_samples(0.0083, None) == 3
    assert range_smoothing_samples(0.078, None) == 3
    # 0.15 m: 18 samples of 8.3 mm, made odd so that the box stays centred; never under three.
    assert range_smoothing_samples(0.0083, 0.15) == 19
    assert range_smoothing_samples(0.078, 0.15) == 3


def test_a_longer_range_smoothing_reaches_the_tracker() -> None:
    # A clean step at bin 60 of 4 mm bins: smoothing over 0.2 m (51 bins) moves the first
    # crossing of the dark-noise threshold about half the box earlier; three samples do not.
    rng = np.random.default_rng(4)
    image = np.where(np.arange(200)[None, :] >= 60, 100.0, 5.0) * rng.gamma(50.0, 1 / 50.0, size=(30, 200))
    common = dict(blanking_m=0.0, persist_m=0.1, ping_smoothing=1, noise_sigmas=1.0, max_step_m=0.02, step_penalty=0.5)
    sharp = follow_first_return(image, 0.004, **common)
    smooth = follow_first_return(image, 0.004, range_smoothing_m=0.2, **common)
    assert np.nanmedian(sharp) == pytest.approx(60.5 * 0.004, abs=2 * 0.004)
    assert np.nanmedian(sharp) - np.nanmedian(smooth) == pytest.approx(0.1, abs=0.03)


def test_clear_step_at_the_onset_and_not_in_noise() -> None:
    from sssbathy.sparse.seabed_path import clear_step_at

    rng = np.random.default_rng(2)
    z = rng.normal(0.0, 0.1, size=(3, 200))
    z[0, 100:] += 2.0  # a step of 20 spreads of what precedes it
    z[1, 100:] += 0.3  # 3 spreads: a two-class contrast, not a clear step
    start = np.zeros(3, dtype=np.int64)
    at = np.full(3, 100)
    assert clear_step_at(z, start, at, persist=30).tolist() == [True, False, False]
    # The window before must be recorded: from the first valid sample on, at least three samples.
    assert not clear_step_at(z, np.full(3, 99), at, persist=30)[0]


def _short_water_long_seabed(pings: int, rng: np.random.Generator) -> tuple[np.ndarray, int]:
    """Integer counts: 60 samples of dark water (mean 2), then a weak nadir onset (6), a bright
    near range (120) from 20 samples later and a long dim far range (12): the two main classes of
    such a ping are bright seabed and the rest, whose median is dim seabed, not water."""
    samples, onset = 800, 60
    mean = np.full(samples, 12.0)
    mean[:onset] = 2.0
    mean[onset : onset + 20] = 6.0
    mean[onset + 20 : onset + 270] = 120.0
    return rng.poisson(np.broadcast_to(mean, (pings, samples))).astype(np.uint16), onset


def test_known_water_sets_the_threshold_where_the_seabed_is_most_of_the_ping() -> None:
    rng = np.random.default_rng(11)
    image, onset = _short_water_long_seabed(200, rng)
    spacing = 0.03
    common = dict(blanking_m=0.3, persist_m=1.0, ping_smoothing=5, noise_sigmas=1.0, max_step_m=0.25, step_penalty=0.5)
    true_m = (onset + 0.5) * spacing
    otsu = follow_first_return(image, spacing, **common)
    # Otsu splits bright seabed from the rest and the weak onset falls below its threshold:
    # picked at the bright near range, 20 samples (0.6 m) late.
    assert np.median(otsu - true_m) == pytest.approx(20 * spacing, abs=2 * spacing)
    # With no seabed known before sample 50 (before the onset), the threshold is that water's.
    known = follow_first_return(image, spacing, no_seabed_end=np.full(200, 50), **common)
    assert np.median(np.abs(known - true_m)) <= 2 * spacing
    assert np.all(np.abs(known - true_m) <= 0.15)


def test_no_seabed_threshold_is_a_high_quantile_of_enough_known_samples() -> None:
    from sssbathy.sparse.seabed_path import MIN_NO_SEABED_SAMPLES, no_seabed_threshold

    x = np.tile(np.r_[np.arange(20.0), np.full(10, 50.0)], (3, 1))
    start = np.array([0, 0, 15])
    threshold = no_seabed_threshold(x, start, np.array([20, MIN_NO_SEABED_SAMPLES - 1, 20]))
    assert threshold[0] == pytest.approx(0.95 * 19)  # linear quantile of 0..19
    assert np.isnan(threshold[1:]).all()  # 7 and 5 known samples: too few


def test_two_classes_up_to_the_pick_and_not_in_noise() -> None:
    from sssbathy.sparse.seabed_path import two_class_levels, two_classes_up_to

    rng = np.random.default_rng(4)
    samples = 1000
    # Ping 0: 40 samples of water (level 1), then a seabed whose far range alternates between
    # bright and dim stretches with a wide spread: as a whole, its two classes are seabed and
    # seabed. Ping 1: noise alone.
    seabed = np.repeat(rng.choice([3.0, 4.6], size=24), 40)[: samples - 40] + rng.normal(0.0, 0.6, samples - 40)
    z = np.stack([np.concatenate([rng.normal(1.0, 0.1, 40), seabed]), rng.normal(0.0, 1.0, samples)])
    whole = np.ones_like(z, dtype=bool)
    dark, spread, bright = two_class_levels(z, whole)
    assert bright[0] - dark[0] < 3.0 * spread[0]  # the whole-ping test says no seabed
    start, end = np.zeros(2, dtype=np.int64), np.full(2, 40 + 25)  # the pick and what follows it
    assert two_classes_up_to(z, start, end).tolist() == [True, False]
    assert not two_classes_up_to(z, start, np.full(2, samples))[1]



def test_first_bright_stretch_end_is_where_three_persists_are_mostly_bright() -> None:
    from sssbathy.sparse.seabed_path import first_bright_stretch_end

    persist = 4  # a stretch is 12 bins with at least 9 above the threshold
    z = -np.ones((3, 60))
    z[0, 20:26] = 1.0  # 6 bright bins: too short
    z[0, 30:42] = 1.0
    z[0, 33:36] = -1.0  # 9 of the 12 bins 30-41 bright: the stretch ends at bin 42
    z[1, 5:50] = 1.0  # bright from bin 5, but only bins from 10 on count
    ends = first_bright_stretch_end(z, np.array([0, 10, 0]), persist)
    assert ends.tolist() == [42, 22, 60]  # ping 2: no stretch, the number of bins


def test_the_path_passes_nothing_before_the_earliest_bin() -> None:
    rng = np.random.default_rng(5)
    pings, samples = 80, 400
    image = _weak_echo_side(pings, samples, np.full(pings, 120), rng)
    image[:, 60:70] += 400  # a bright echo before the seabed in every ping
    common = dict(blanking_m=0.5, persist_m=1.0, ping_smoothing=5, noise_sigmas=1.0, max_step_m=0.25, step_penalty=0.5)
    free = follow_first_return(image, 0.05, **common)
    held = follow_first_return(image, 0.05, earliest=np.full(pings, 80), **common)
    assert np.nanmedian(free) < 80 * 0.05  # the echo is taken where nothing holds the path back
    assert np.all(np.abs(held - 120.5 * 0.05) <= 0.2)  # within 4 bins: 3 late (1-2 without the echo)
