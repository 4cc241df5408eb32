"""The survey check: its weight rule, the grid blend, which soundings it hides, and whole runs with a
deliberately wrong network and with an estimator that knows the truth."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import open3d as o3d
import pytest
import rasterio
import torch
from affine import Affine

from sssbathy.association import associate, concat_soundings
from sssbathy.evaluate import load_comparison, metrics
from sssbathy.nn.checkpoint import load_checkpoint, save_checkpoint
from sssbathy.pipeline import load_pipeline, run_pipeline
from sssbathy.pipeline.config import StageSpec
from sssbathy.products import DepthEstimate, FusedGrid, Soundings, SparseDepth
from sssbathy.sim.simulate import load_truth
from sssbathy.sparse.altimeter import AltimeterOptions, AltimeterSource
from sssbathy.stages.base import Estimator, GridSpec, RunContext
from sssbathy.estimators.sparse_interp import SparseInterpEstimator
from sssbathy.fusers.cellwise import WeightedFuser, WeightedOptions
from sssbathy.survey_check import FAR_FACTOR, SurveyCheck, blend_grids, check_line, hidden_rounds, reference_points, trust_weight
from sssbathy.weights import builtin_members
from tests.helpers import UTM33, crossing_survey, flat_swath


@pytest.mark.parametrize(("ratio", "weight"), [(0.4, 1.0), (1.0, 1.0), (1.125, 0.5), (1.25, 0.0), (3.0, 0.0), (float("nan"), 0.0)])
def test_trust_weight(ratio: float, weight: float) -> None:
    assert trust_weight(ratio) == pytest.approx(weight, abs=1e-12)


def _grid(depth: np.ndarray, west: float, north: float, sigma: float) -> FusedGrid:
    count = np.where(np.isfinite(depth), 2.0, 0.0)
    return FusedGrid(depth.astype(np.float32), np.where(np.isfinite(depth), 1 / sigma**2, np.nan).astype(np.float32),
                     count.astype(np.float32), Affine(1.0, 0, west, 0, -1.0, north), UTM33, 1.0)


def test_blend_grids_on_the_union_of_two_lattice_aligned_grids() -> None:
    net = _grid(np.full((2, 3), 10.0), west=100.0, north=50.0, sigma=0.2)  # cols 100..102, rows 49..48
    ref = _grid(np.full((3, 2), 12.0), west=101.0, north=49.0, sigma=0.4)  # cols 101..102, rows 48..46
    assert blend_grids(net, ref, 1.0) is net
    half = blend_grids(net, ref, 0.5)
    assert half.shape == (4, 3) and (half.transform.c, half.transform.f) == (100.0, 50.0)
    # Row 1 (north 49..48), cols 101-102: both grids; row 0: the network only; rows 2-3: the reference only.
    np.testing.assert_allclose(half.depth_m[1, 1:], 11.0)
    np.testing.assert_allclose(half.depth_m[0], 10.0)
    np.testing.assert_allclose(half.depth_m[2:, 1:], 12.0)
    assert np.isnan(half.depth_m[2:, 0]).all()
    np.testing.assert_allclose(1 / np.sqrt(half.confidence[1, 1:]), 0.3, rtol=1e-5)
    np.testing.assert_allclose(half.depth_shift_m[1, 1:], 1.0)
    none = blend_grids(net, ref, 0.0)
    assert np.isnan(none.depth_m[0]).all() and np.isnan(none.depth_shift_m[0]).all()
    np.testing.assert_allclose(none.depth_m[1:, 1:], 12.0)


def test_hidden_rounds_hide_each_side_s_neighbour_then_the_rest() -> None:
    # Three parallel lines 20 m apart over a flat seabed (altitude 10 m, 40 m range) and a crossing one.
    lines = [flat_swath(pings=200, speed_mps=0.5, x0=500_000.0 + 20.0 * j, source=f"l{j}.npz") for j in range(3)]
    lines.append(flat_swath(pings=200, heading_deg=90.0, x0=499_990.0, y0=6_400_012.0, speed_mps=1.0, source="cross.npz"))
    source = AltimeterSource(AltimeterOptions(), RunContext(crs=UTM33))
    soundings = [source.soundings(s) for s in lines]
    middle = lines[1]
    sparse = SparseDepth(soundings[1], associate(middle, concat_soundings(soundings)))
    rounds = hidden_rounds(middle, sparse, [soundings[0], soundings[2], soundings[3]])
    assert len(rounds) == 2
    r_s = (np.arange(middle.n_samples) + 0.5) * middle.sample_spacing_m[0]
    neighbour = {"port": soundings[0], "starboard": soundings[2]}
    for side in ("port", "starboard"):
        view, masks = rounds[0][0].image, rounds[0][1]
        mask = masks[side]
        assert mask.any()
        # Round 1 hides exactly the neighbour on that side: its track, 20 m across, ~22.4 m slant range.
        assert np.all(np.abs(r_s[np.nonzero(mask)[1]] - np.hypot(20.0, 10.0)) < 1.0)
        np.testing.assert_array_equal(mask, getattr(associate(middle, neighbour[side]), f"{side}_mask")
                                      & ~getattr(view, f"{side}_mask") & (r_s >= FAR_FACTOR * 10.0)[None, :])
        # The crossing line stays in view in round 1 and is what round 2 hides.
        crossing = getattr(associate(middle, soundings[3]), f"{side}_mask")
        assert (getattr(view, f"{side}_mask") & crossing).any()
        assert (rounds[1][1][side] & crossing).any()
        assert not (rounds[1][1][side] & getattr(associate(middle, neighbour[side]), f"{side}_mask")).any()
    # A line without soundings of its own has nothing to be estimated from: no round.
    empty = SparseDepth(_without_nadir(soundings[1]), sparse.image)
    assert hidden_rounds(middle, empty, soundings[:1]) == []


def _without_nadir(soundings: Soundings) -> Soundings:
    return replace(soundings, nadir_depth_m=np.full_like(soundings.nadir_depth_m, np.nan))


@pytest.fixture(scope="module")
def survey(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The tiny preset with three lines and a crossing line, and a pipeline file for it."""
    return crossing_survey(tmp_path_factory.mktemp("survey_check"), 0.5, [
        "{type: writers.geotiff, options: {depth_path: out/depth.tif, confidence_path: out/confidence.tif}}",
        "{type: writers.pointcloud, options: {path: out/points.ply}}"])


def _run(survey: Path, name: str, overrides: list[str], estimator: StageSpec | None = None):
    pipeline = load_pipeline(survey / "pipeline.yaml", [f"writers.0.options.depth_path=out/{name}.tif",
                                                         f"writers.0.options.confidence_path=out/{name}.conf.tif",
                                                         f"writers.1.options.path=out/{name}.ply", *overrides])
    if estimator is not None:
        pipeline.estimator = estimator
    summary = run_pipeline(pipeline)
    depth = survey / "out" / f"{name}.tif"
    return summary, metrics(load_comparison(depth, survey / "terrain.tif"))["mae_m"], depth


def test_a_deliberately_wrong_network_is_pulled_back_to_the_interpolation(survey: Path) -> None:
    member = load_checkpoint(*builtin_members("builtin")[0])
    with torch.no_grad():  # every depth 5 % of the slant range too deep (1 m at this survey's 20 m range)
        member.model.head.bias[0] += 0.05 / member.model.arch.output_unit
    save_checkpoint(member.model, survey / "wrong.pt", dict(member.meta))
    wrong = ["estimator.type=estimators.fcn", f"estimator.options.weights={survey / 'wrong.pt'}"]
    _, interp_mae, _ = _run(survey, "interp", [])
    checked, checked_mae, depth = _run(survey, "wrong_checked", wrong)
    result = checked.survey_check
    # At the hidden soundings the network is far off (every depth it gives is about 1 m too deep) ...
    assert result.pixels >= 100 and result.estimator_mae_m > 2 * result.reference_mae_m
    assert result.ratio > 1.25 and result.applied_weight == 0.0
    assert checked_mae == pytest.approx(interp_mae, rel=0.05)  # ... and the checked map is the interpolation's
    with rasterio.open(depth) as src:
        tag = json.loads(src.tags()["SSSBATHY_SURVEY_CHECK"])
    assert tag["estimator_weight"] == 0.0 and tag["checked"] and tag["mode"] == "blend"
    # The point cloud follows the map: its points, fused per cell as fusers.weighted does, give the grid's depths.
    cloud = o3d.t.io.read_point_cloud(str(survey / "out" / "wrong_checked.ply"))
    xyz = cloud.point.positions.numpy()
    weight = 1.0 / np.maximum(cloud.point.sigma.numpy()[:, 0].astype(np.float64), 1e-3) ** 2
    grid = checked.grid
    row, col, inside = grid.cells(xyz[:, 0], xyz[:, 1])
    assert inside.all()
    cell = row * grid.shape[1] + col
    fused = np.bincount(cell, weight * xyz[:, 2], grid.depth_m.size) / np.maximum(np.bincount(cell, weight, grid.depth_m.size), 1e-300)
    has = np.bincount(cell, minlength=grid.depth_m.size) > 0
    np.testing.assert_allclose(fused[has], grid.depth_m.ravel()[has], atol=2e-3)


class TruthEstimator(Estimator):
    """A 'learned' estimator that returns the simulated truth: the check must leave its map alone."""

    name = "estimators.truth_for_tests"
    learned = True

    def estimate(self, swath, sparse: SparseDepth) -> DepthEstimate:
        truth = load_truth(Path(swath.source).parent.parent / "truth" / Path(swath.source).name)
        sigma = np.full(truth["port_depth_m"].shape, 0.05, np.float32)
        return DepthEstimate(truth["port_depth_m"].astype(np.float32), truth["starboard_depth_m"].astype(np.float32),
                             sigma, sigma.copy())


def test_an_estimator_that_fits_the_survey_keeps_its_map(survey: Path) -> None:
    spec = StageSpec("estimator", TruthEstimator, TruthEstimator.Options())
    checked, checked_mae, _ = _run(survey, "truth_checked", [], spec)
    _, as_is_mae, _ = _run(survey, "truth_as_is", ["survey_check=report"], spec)
    result = checked.survey_check
    assert result.checked and result.ratio < 0.5 and result.applied_weight == 1.0
    assert checked_mae == as_is_mae
    assert checked.grid.depth_shift_m is None


def test_baselines_and_off_are_not_checked(survey: Path) -> None:
    summary, _, _ = _run(survey, "interp_plain", [])
    assert summary.survey_check is None
    spec = StageSpec("estimator", TruthEstimator, TruthEstimator.Options())
    summary, _, _ = _run(survey, "truth_off", ["survey_check=off"], spec)
    assert summary.survey_check is None


def test_a_line_without_any_sparse_depth_is_left_out_of_the_reference_map() -> None:
    swath = flat_swath()
    context = RunContext(crs=UTM33)
    none = concat_soundings([])
    none = replace(none, nadir_depth_m=np.full(swath.n_pings, np.nan))
    check = SurveyCheck("blend", SparseInterpEstimator(SparseInterpEstimator.Options(), context),
                        WeightedFuser(WeightedOptions(), context, GridSpec(1.0)))
    sparse = SparseDepth(none, associate(swath, none))
    check.add_sums(check_line(swath, sparse, SparseInterpEstimator(SparseInterpEstimator.Options(), context),
                              check.reference, []))
    assert reference_points(swath, sparse, check.reference) is None and check.result().pixels == 0
