"""Training end to end on a tiny simulated dataset: checkpoints, resume, and the estimator using them."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from sssbathy.cli.main import cli
from sssbathy.dataset import build_dataset, survey_from_folder
from sssbathy.errors import ConfigError
from sssbathy.estimators.fcn import FcnEstimator, FcnOptions, combine_estimates
from sssbathy.formats.npz import load_swath
from sssbathy.nn.checkpoint import load_checkpoint
from sssbathy.nn.train import TrainSettings, train
from sssbathy.association import associate, concat_soundings
from sssbathy.products import SparseDepth
from sssbathy.sim.settings import resolve_settings
from sssbathy.sim.simulate import load_truth, simulate_survey
from sssbathy.sim.sonar import WATER_COLUMN
from sssbathy.sparse.altimeter import AltimeterOptions, AltimeterSource
from sssbathy.sparse.base import SparseOptions
from sssbathy.sparse.none import NoSparseSource
from sssbathy.stages.base import RunContext

FAST = dict(steps_per_epoch=4, batch=2, crop_pings=32, width=4, blocks=1, val_windows=4)


@pytest.fixture(scope="module")
def data(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    root = tmp_path_factory.mktemp("train")
    # Hull-mounted, without the sea surface, with the original image-formation models: the randomised
    # survey this test's thresholds were set on (the training mechanics are under test here, not the domain).
    settings, _ = resolve_settings("tiny", {"lines": 2, "crossing_lines": 1, "randomize": True, "platform": "hull",
                                            "surface_echo": 0.0, "multipath": 0.0, "near_blanking_m": 0.0,
                                            "scattering_law": "lambert", "beam_pattern": "gaussian", "tvg_law": "matched",
                                            "speckle": "rayleigh"}, seed=12)
    simulate_survey(settings, root / "survey", seed=12)
    result = CliRunner().invoke(cli, ["-q", "dataset", "--survey", str(root / "survey"), "--out", str(root / "data"),
                                      "--bins", "64", "--window", "64", "--split", "2,1,0"])
    assert result.exit_code == 0, result.output
    return root / "survey", root / "data"


def test_train_writes_checkpoints_and_resumes(data, tmp_path: Path) -> None:
    _, dataset = data
    out = tmp_path / "model"
    result = train(dataset, out, TrainSettings(epochs=2, **FAST))
    assert result["epochs"] == 2 and (out / "best.pt").is_file() and (out / "last.pt").is_file()
    history = json.loads((out / "history.json").read_text())
    assert [h["epoch"] for h in history] == [1, 2] and all(np.isfinite(h["val_nll"]) for h in history)
    loaded = load_checkpoint(out / "best.pt", bins=64)
    assert loaded.meta["provenance"]["lines"] == 3 and loaded.meta["sparse_channel"] == "used"
    final = load_checkpoint(out / "final.pt", bins=64).meta
    assert final["best_epoch"] == 2 and final["selection"] == "final epoch" and len(final["history"]) == 2
    resumed = train(dataset, out, TrainSettings(epochs=3, **FAST), resume=True)
    assert [h["epoch"] for h in resumed["history"]] == [1, 2, 3]
    finished = train(dataset, out, TrainSettings(epochs=3, **FAST), resume=True)  # nothing left to train
    assert finished["epochs"] == 3 and load_checkpoint(out / "final.pt", bins=64).meta["best_epoch"] == 3


@pytest.mark.parametrize("beta", [0.0, 1.0])
def test_training_reduces_the_validation_nll(data, tmp_path: Path, beta: float) -> None:
    _, dataset = data
    result = train(dataset, tmp_path / "m", TrainSettings(epochs=6, beta=beta, **{**FAST, "steps_per_epoch": 10, "width": 8, "lr": 3e-3}))
    nll = [h["val_nll"] for h in result["history"]]  # the plain Laplace NLL, whatever beta trained with
    assert min(nll[1:]) < nll[0] - 0.3


def test_sidescan_only_flag_and_ensemble_cli(data, tmp_path: Path) -> None:
    _, dataset = data
    out = tmp_path / "ens"
    result = CliRunner().invoke(cli, ["-q", "train", str(dataset), "--out", str(out), "--epochs", "1", "--steps", "2",
                                      "--batch", "2", "--crop", "32", "--width", "4", "--blocks", "1", "--ensemble", "2",
                                      "--zero-sparse"])
    assert result.exit_code == 0, result.output
    for member in ("member_0", "member_1"):
        assert load_checkpoint(out / member / "best.pt").meta["sparse_channel"] == "zeroed"


def test_estimator_with_trained_weights(data, tmp_path: Path) -> None:
    survey, dataset = data
    out = tmp_path / "m"
    train(dataset, out, TrainSettings(epochs=1, **FAST))
    swath = load_swath(sorted((survey / "lines").glob("*.npz"))[0])
    ctx = RunContext(crs=swath.crs)
    soundings = AltimeterSource(AltimeterOptions(), ctx).soundings(swath)
    estimator = FcnEstimator(FcnOptions(weights=f"{out / 'best.pt'},{out / 'best.pt'}"), ctx)
    estimate = estimator.estimate(swath, SparseDepth(soundings, associate(swath, concat_soundings([soundings]))))
    assert estimate.port_depth_m.shape == swath.port.shape
    valid = np.isfinite(estimate.starboard_depth_m)
    assert valid.any() and (estimate.starboard_sigma_m[valid] > 0).all()
    again = estimator.estimate(swath, SparseDepth(soundings, associate(swath, concat_soundings([soundings]))))
    np.testing.assert_array_equal(np.nan_to_num(again.starboard_depth_m), np.nan_to_num(estimate.starboard_depth_m))


def test_unknown_builtin_name() -> None:
    estimator = FcnEstimator(FcnOptions(weights="builtin-nope"), RunContext(crs=None))
    with pytest.raises(ConfigError, match="no shipped weights named 'builtin-nope'"):
        estimator.members()


def test_line_without_any_sparse_depth_uses_the_no_sparse_weights(data, tmp_path: Path, caplog) -> None:
    survey, dataset = data
    with_sparse, without = tmp_path / "with", tmp_path / "without"
    train(dataset, with_sparse, TrainSettings(epochs=1, **FAST))
    train(dataset, without, TrainSettings(epochs=1, zero_sparse=True, **FAST))
    swath = load_swath(sorted((survey / "lines").glob("*.npz"))[0])
    ctx = RunContext(crs=swath.crs)
    nothing = NoSparseSource(SparseOptions(), ctx).soundings(swath)
    sparse = SparseDepth(nothing, associate(swath, nothing))
    assert nothing.count == 0 and sparse.image.count == 0
    fallback = FcnEstimator(FcnOptions(weights=str(with_sparse / "best.pt"), no_sparse_weights=str(without / "best.pt")), ctx)
    with caplog.at_level(logging.WARNING):
        estimate = fallback.estimate(swath, sparse)
    direct = FcnEstimator(FcnOptions(weights=str(without / "best.pt")), ctx).estimate(swath, sparse)
    np.testing.assert_array_equal(np.nan_to_num(estimate.port_depth_m), np.nan_to_num(direct.port_depth_m))
    assert "no sparse depth for this line" in caplog.text
    skipped = FcnEstimator(FcnOptions(weights=str(with_sparse / "best.pt"), no_sparse_weights="none"), ctx).estimate(swath, sparse)
    assert np.isnan(skipped.port_depth_m).all() and np.isnan(skipped.starboard_sigma_m).all()


def test_training_on_two_datasets_and_resuming_on_other_ones(data, tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    survey, dataset = data
    other = tmp_path / "other"
    # The library call, not the CLI: the CLI's logging set-up would remove caplog's handler.
    build_dataset([survey_from_folder(survey)], AltimeterSource(AltimeterOptions(), RunContext(crs=None)),
                  other, bins=64, window=64, fractions=(1, 1, 0), seed=3)
    out = tmp_path / "both"
    train([dataset, other], out, TrainSettings(epochs=1, **FAST))
    meta = load_checkpoint(out / "best.pt", bins=64).meta
    assert meta["provenance"]["lines"] == 6 and str(other) in meta["provenance"]["dataset"]
    with caplog.at_level(logging.WARNING):
        resumed = train([dataset], out, TrainSettings(epochs=2, **FAST), resume=True)
    assert "other datasets" in caplog.text
    # The best NLL restarted on the new validation windows, so epoch 2 is the best so far.
    assert resumed["best_val_nll"] == resumed["history"][-1]["val_nll"]
    assert load_checkpoint(out / "best.pt", bins=64).meta["best_epoch"] == 2


def test_datasets_of_different_window_sizes_are_refused(data, tmp_path: Path) -> None:
    survey, dataset = data
    small = tmp_path / "small"
    result = CliRunner().invoke(cli, ["-q", "dataset", "--survey", str(survey), "--out", str(small),
                                      "--bins", "32", "--window", "64", "--split", "2,1,0"])
    assert result.exit_code == 0, result.output
    result = CliRunner().invoke(cli, ["train", str(dataset), str(small), "--out", str(tmp_path / "m"), "--epochs", "1"])
    assert result.exit_code != 0
    assert str(small) in result.output and "bins = 32" in result.output and len(result.output.strip().splitlines()) == 1


def test_a_saved_checkpoint_scores_as_training_scored_it(data, tmp_path: Path) -> None:
    from sssbathy.nn.train import WindowSet, score_checkpoint

    _, dataset = data
    result = train(dataset, tmp_path / "m", TrainSettings(epochs=1, **FAST))
    final = load_checkpoint(tmp_path / "m" / "final.pt", bins=64)
    score = score_checkpoint(final.model, final.meta, WindowSet(dataset, "val"))
    assert score["mae_m"] == pytest.approx(result["history"][-1]["val_mae_m"], rel=1e-5)
    assert score["nll"] == pytest.approx(result["history"][-1]["val_nll"], rel=1e-5)


def test_datasets_with_different_priors_are_refused_and_the_prior_is_recorded(data, tmp_path: Path) -> None:
    survey, dataset = data
    older = tmp_path / "older"
    result = CliRunner().invoke(cli, ["-q", "dataset", "--survey", str(survey), "--out", str(older), "--bins", "64",
                                      "--window", "64", "--split", "2,1,0", "--prior", "slant-range"])
    assert result.exit_code == 0, result.output
    assert json.loads((older / "meta.json").read_text())["prior"] == "slant-range"
    result = CliRunner().invoke(cli, ["train", str(dataset), str(older), "--out", str(tmp_path / "m"), "--epochs", "1"])
    assert result.exit_code != 0 and len(result.output.strip().splitlines()) == 1
    assert str(older) in result.output and "prior = slant-range" in result.output
    train(older, tmp_path / "old", TrainSettings(epochs=1, **FAST))
    assert load_checkpoint(tmp_path / "old" / "best.pt", bins=64).meta["prior"] == "slant-range"
    # --init across priors: refused for a network that uses the prior, allowed for a sidescan-only one.
    from sssbathy.errors import DataFileError

    with pytest.raises(DataFileError, match="trained with the slant-range prior"):
        train(dataset, tmp_path / "new", TrainSettings(epochs=1, init=str(tmp_path / "old" / "best.pt"), **FAST))
    train(older, tmp_path / "old-sso", TrainSettings(epochs=1, zero_sparse=True, **FAST))
    train(dataset, tmp_path / "new-sso", TrainSettings(epochs=1, zero_sparse=True, init=str(tmp_path / "old-sso" / "best.pt"), **FAST))
    assert load_checkpoint(tmp_path / "new-sso" / "best.pt", bins=64).meta["sparse_channel"] == "zeroed"


def test_the_estimator_uses_the_prior_its_weights_were_trained_with(data, tmp_path: Path, monkeypatch) -> None:
    import sssbathy.nn.inputs as inputs_module
    from sssbathy.nn.checkpoint import save_checkpoint

    survey, dataset = data
    train(dataset, tmp_path / "m", TrainSettings(epochs=1, **FAST))
    member = load_checkpoint(tmp_path / "m" / "best.pt", bins=64)
    legacy = {k: v for k, v in member.meta.items() if k != "prior"}  # as written before the prior was recorded
    save_checkpoint(member.model, tmp_path / "legacy.pt", legacy)
    seen = []
    real = inputs_module.sparse_prior
    monkeypatch.setattr(inputs_module, "sparse_prior", lambda *a, **k: seen.append(a[-1]) or real(*a, **k))
    swath = load_swath(sorted((survey / "lines").glob("*.npz"))[0])
    ctx = RunContext(crs=None)
    soundings = AltimeterSource(AltimeterOptions(), ctx).soundings(swath)
    sparse = SparseDepth(soundings, associate(swath, soundings))
    for weights in (tmp_path / "m" / "best.pt", tmp_path / "legacy.pt"):
        FcnEstimator(FcnOptions(weights=str(weights)), ctx).estimate(swath, sparse)
    assert seen == ["nadir-anchored"] * 2 + ["slant-range"] * 2  # one call per side
    mixed = FcnEstimator(FcnOptions(weights=f"{tmp_path / 'm' / 'best.pt'},{tmp_path / 'legacy.pt'}"), ctx)
    with pytest.raises(ConfigError, match="different priors"):
        mixed.members()


def test_training_can_start_from_a_narrower_checkpoint(data, tmp_path: Path) -> None:
    from sssbathy.nn.train import WindowSet, score_checkpoint

    _, dataset = data
    train(dataset, tmp_path / "narrow", TrainSettings(epochs=1, **FAST))
    narrow = load_checkpoint(tmp_path / "narrow" / "best.pt", bins=64)
    start = score_checkpoint(narrow.model, narrow.meta, WindowSet(dataset, "val"))
    # lr 0: the weights do not move, so the widened network must score exactly as the narrow one did.
    settings = TrainSettings(epochs=1, init=str(tmp_path / "narrow" / "best.pt"), warmup_steps=2,
                             **{**FAST, "width": 6, "lr": 0.0})
    result = train(dataset, tmp_path / "wide", settings)
    assert result["history"][0]["val_mae_m"] == pytest.approx(start["mae_m"], rel=1e-4)
    wide = load_checkpoint(tmp_path / "wide" / "best.pt", bins=64).meta
    assert wide["architecture"]["width"] == 6
    assert wide["provenance"]["initialised_from"]["sha256"] == narrow.sha256


@pytest.mark.parametrize("change, message", [({"blocks": 2}, "residual blocks"), ({"width": 2}, "wider than --width"),
                                             ({"zero_sparse": True}, "sparse channel used")])
def test_a_checkpoint_that_cannot_start_the_training_is_refused(data, tmp_path: Path, change: dict, message: str) -> None:
    from sssbathy.errors import DataFileError

    _, dataset = data
    train(dataset, tmp_path / "narrow", TrainSettings(epochs=1, **FAST))
    init = tmp_path / "narrow" / "best.pt"
    with pytest.raises(DataFileError, match=message) as error:
        train(dataset, tmp_path / "wide", TrainSettings(epochs=1, init=str(init), **{**FAST, **change}))
    assert str(init) in str(error.value)
    assert not (tmp_path / "wide" / "best.pt").exists()


def test_the_cli_widens_with_init(data, tmp_path: Path) -> None:
    _, dataset = data
    train(dataset, tmp_path / "narrow", TrainSettings(epochs=1, **FAST))
    result = CliRunner().invoke(cli, ["-q", "train", str(dataset), "--out", str(tmp_path / "wide"), "--epochs", "1", "--steps", "2",
                                      "--batch", "2", "--crop", "32", "--width", "8", "--blocks", "1", "--warmup", "10",
                                      "--init", str(tmp_path / "narrow" / "best.pt")])
    assert result.exit_code == 0, result.output
    meta = load_checkpoint(tmp_path / "wide" / "best.pt").meta
    assert meta["architecture"]["width"] == 8 and meta["training"]["warmup_steps"] == 10
    assert meta["provenance"]["initialised_from"]["width"] == 4


@pytest.mark.parametrize("sidescan_only", [True, False])
def test_no_estimates_in_the_water_column(data, tmp_path: Path, sidescan_only: bool) -> None:
    """The network's output before the first return means nothing (it was masked in training); it must not be kept."""
    survey, dataset = data
    train(dataset, tmp_path, TrainSettings(epochs=1, zero_sparse=sidescan_only, **FAST))
    line = sorted((survey / "lines").glob("*.npz"))[0]
    swath = load_swath(line)
    truth = load_truth(survey / "truth" / line.name)
    ctx = RunContext(crs=swath.crs)
    soundings = AltimeterSource(AltimeterOptions(), ctx).soundings(swath)
    estimate = FcnEstimator(FcnOptions(weights=str(tmp_path / "best.pt")), ctx).estimate(swath, SparseDepth(soundings, associate(swath, soundings)))
    r_s = (np.arange(swath.n_samples) + 0.5) * swath.sample_spacing_m[:, None]
    for side in ("port", "starboard"):
        water = truth[f"{side}_code"] == WATER_COLUMN
        estimated = np.isfinite(getattr(estimate, f"{side}_depth_m"))
        assert water.mean() > 0.05 and estimated.mean() > 0.3
        if sidescan_only:
            # Blanked at the bottom tracker's pick, which sits on the rise of the first return:
            # allow the rise itself (a few samples), nothing further into the water column.
            first = np.argmax(~water, axis=1)[:, None]
            assert not (estimated & water & (np.arange(swath.n_samples)[None, :] < first - 5)).any()
            assert (estimated & water).sum() < 0.01 * water.sum()
        else:
            # Blanked at the altitude: nothing nearer than it, so nothing in the water column.
            assert not (estimated & (r_s < swath.altitude_m[:, None])).any()
            assert not (estimated & water).any()


def test_without_own_nadir_chooses_the_weights_of_lines_with_only_other_lines_soundings(data, tmp_path: Path) -> None:
    survey, dataset = data
    with_sparse, without = tmp_path / "with", tmp_path / "without"
    train(dataset, with_sparse, TrainSettings(epochs=1, **FAST))
    train(dataset, without, TrainSettings(epochs=1, zero_sparse=True, **FAST))
    paths = sorted((survey / "lines").glob("*.npz"))
    swaths = [load_swath(path) for path in paths]
    ctx = RunContext(crs=swaths[0].crs)
    others = concat_soundings([AltimeterSource(AltimeterOptions(), ctx).soundings(s) for s in swaths[1:]])
    own = NoSparseSource(SparseOptions(), ctx).soundings(swaths[0])
    sparse = SparseDepth(own, associate(swaths[0], others))
    assert own.count == 0 and sparse.image.count > 0  # the crossing line's soundings only
    main, fallback = str(with_sparse / "best.pt"), str(without / "best.pt")
    def estimate(**options: str):
        return FcnEstimator(FcnOptions(weights=main, no_sparse_weights=fallback, **options), ctx).estimate(swaths[0], sparse)

    main_only, alone, both = estimate(without_own_nadir="main"), estimate(without_own_nadir="sidescan-only"), estimate()
    direct_fallback = FcnEstimator(FcnOptions(weights=fallback), ctx).estimate(swaths[0], sparse)
    np.testing.assert_array_equal(np.nan_to_num(alone.port_depth_m), np.nan_to_num(direct_fallback.port_depth_m))
    assert not np.array_equal(np.nan_to_num(alone.port_depth_m), np.nan_to_num(main_only.port_depth_m))
    # The default combines the two.
    combined = combine_estimates(main_only, direct_fallback)
    np.testing.assert_array_equal(np.nan_to_num(both.port_depth_m), np.nan_to_num(combined.port_depth_m))
    # Where both have an estimate the combined depth lies between them.
    a, b, c = main_only.starboard_depth_m, direct_fallback.starboard_depth_m, both.starboard_depth_m
    in_both = np.isfinite(a) & np.isfinite(b)
    assert in_both.any()
    assert np.all(c[in_both] >= np.minimum(a, b)[in_both] - 1e-4) and np.all(c[in_both] <= np.maximum(a, b)[in_both] + 1e-4)

