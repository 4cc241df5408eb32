"""Fusers against hand-computed cells, and the tiled accumulator's grid geometry."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
import rasterio.transform
from pyproj import CRS
from shapely.geometry import box

from sssbathy.errors import DataError
from sssbathy.fusers.accumulator import TILE, CellAccumulator
from sssbathy.fusers.cellwise import MeanFuser, MeanOptions, ThresholdFuser, ThresholdOptions, WeightedFuser, WeightedOptions
from sssbathy.products import PlacedPoints
from sssbathy.stages.base import GridSpec, RunContext

CRS33 = CRS.from_epsg(32633)


def _points(values: list[tuple[float, float, float, float]]) -> PlacedPoints:
    a = np.array(values, dtype=np.float64)
    return PlacedPoints(a[:, 0], a[:, 1], a[:, 2], a[:, 3])


# Two cells of 1 m: cell A (x in [10, 11)) has depths 10 (sigma 0.1) and 12 (sigma 0.2);
# cell B (x in [11, 12)) has one depth 20 with sigma 2.
POINTS = [(10.2, 5.5, 10.0, 0.1), (10.7, 5.1, 12.0, 0.2), (11.5, 5.5, 20.0, 2.0)]


def _fuse(cls, options, aoi=None):
    fuser = cls(options, RunContext(crs=CRS33), GridSpec(1.0, aoi=aoi))
    fuser.add(_points(POINTS))
    return fuser.result()


def test_weighted_mean_and_confidence() -> None:
    grid = _fuse(WeightedFuser, WeightedOptions())
    assert grid.shape == (1, 2)
    w1, w2 = 1 / 0.1**2, 1 / 0.2**2
    assert grid.depth_m[0, 0] == pytest.approx((w1 * 10 + w2 * 12) / (w1 + w2), rel=1e-6)
    assert grid.confidence[0, 0] == pytest.approx((w1 + w2) / 2, rel=1e-6)
    assert grid.count[0, 0] == 2 and grid.count[0, 1] == 1
    assert grid.depth_m[0, 1] == pytest.approx(20.0)
    assert tuple(grid.transform)[:6] == (1.0, 0.0, 10.0, 0.0, -1.0, 6.0)


def test_plain_mean() -> None:
    grid = _fuse(MeanFuser, MeanOptions())
    assert grid.depth_m[0, 0] == pytest.approx(11.0)
    assert grid.confidence[0, 0] == pytest.approx((100 + 25) / 2, rel=1e-6)


def test_threshold_drops_uncertain_estimates() -> None:
    grid = _fuse(ThresholdFuser, ThresholdOptions(max_sigma_m=0.15))
    assert grid.shape == (1, 1)  # cell B had only an estimate with sigma 2
    assert grid.depth_m[0, 0] == pytest.approx(10.0)


def test_aoi_sets_the_grid_and_masks_cells() -> None:
    # The grid spans the AOI's bounds snapped to the lattice, whichever cells have data: cell A
    # (x 10-11) lies outside it, cell B (x 11-12, y 5-6) is row 4, column 0 of it.
    grid = _fuse(WeightedFuser, WeightedOptions(), aoi=box(11.0, 0.0, 20.0, 10.0))
    assert grid.shape == (10, 9) and tuple(grid.transform)[:6] == (1.0, 0.0, 11.0, 0.0, -1.0, 10.0)
    assert grid.depth_m[4, 0] == pytest.approx(20.0) and grid.count[4, 0] == 1
    assert np.isfinite(grid.depth_m).sum() == 1
    # A triangle: the cells of its bounding box outside it are masked.
    grid = _fuse(WeightedFuser, WeightedOptions(), aoi=shapely.Polygon([(10, 5), (12, 5), (10, 6.6)]))
    assert grid.shape == (2, 2) and grid.depth_m[1, 0] == pytest.approx(10.0 * 0.8 + 12.0 * 0.2, rel=1e-6)
    assert np.isnan(grid.depth_m[1, 1]) and grid.count[1, 1] == 0  # cell B's centre lies outside the triangle


def test_accumulator_across_tiles_and_negative_coordinates() -> None:
    acc = CellAccumulator(0.5)
    rng = np.random.default_rng(1)
    x = rng.uniform(-200, 300, 20_000)
    y = rng.uniform(-50, 400, 20_000)
    depth = 10 + 0.01 * x + 0.02 * y
    w = np.ones_like(x)
    acc.add(x, y, depth, w, w)
    acc.add(x[:10], y[:10], depth[:10], w[:10], w[:10])  # a second line over the same cells
    assert len(acc._tiles) > 4
    grid = acc.grid(CRS33)
    rows, cols = np.nonzero(grid.count > 0)
    cx, cy = (np.asarray(v) for v in rasterio.transform.xy(grid.transform, rows, cols))
    # Every cell's mean depth is that of the plane at a point inside the cell (within half a cell).
    np.testing.assert_allclose(grid.depth_m[rows, cols], 10 + 0.01 * cx + 0.02 * cy, atol=0.5 * 0.03 + 1e-4)
    assert grid.count.sum() == 20_010
    assert grid.transform.a == 0.5 and grid.transform.e == -0.5
    assert grid.transform.c == pytest.approx(np.floor(x.min() / 0.5) * 0.5)
    assert grid.transform.f == pytest.approx((np.floor(y.max() / 0.5) + 1) * 0.5)
    assert TILE == 256


def test_empty_fuser_gives_no_grid() -> None:
    fuser = WeightedFuser(WeightedOptions(), RunContext(crs=CRS33), GridSpec(1.0))
    assert fuser.result() is None


@pytest.mark.parametrize("origin", [(500_000.0, 6_400_000.0), (-120.0, -35.0)])
@pytest.mark.parametrize("chunk, dense_limit", [(1 << 16, 16_000_000), (1000, 16_000_000), (1000, 50)])
def test_accumulator_chunks_and_sparse_boxes_match_a_direct_sum(monkeypatch, chunk: int, dense_limit: int,
                                                                origin: tuple[float, float]) -> None:
    """Chunked, threaded and sorted paths all give the per-cell sums computed directly."""
    import sssbathy.fusers.accumulator as accumulator

    monkeypatch.setattr(accumulator, "CHUNK", chunk)
    monkeypatch.setattr(accumulator, "DENSE_LIMIT", dense_limit)
    rng = np.random.default_rng(4)
    n = 30_000
    x = origin[0] + np.sort(rng.uniform(0, 150, n))  # ordered along x, like a line's pings
    y = origin[1] + rng.uniform(0, 60, n)
    depth = rng.uniform(10, 20, n)
    weight = rng.uniform(0.5, 4.0, n)
    acc = CellAccumulator(0.5)
    acc.add(x, y, depth, weight, weight)
    grid = acc.grid(CRS33)
    cells = np.c_[np.floor(x / 0.5), np.floor(y / 0.5)].astype(np.int64)
    keys, inverse = np.unique(cells, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    expect = np.bincount(inverse, weights=weight * depth) / np.bincount(inverse, weights=weight)
    rows, cols = rasterio.transform.rowcol(grid.transform, (keys[:, 0] + 0.5) * 0.5, (keys[:, 1] + 0.5) * 0.5)
    np.testing.assert_allclose(grid.depth_m[rows, cols], expect, rtol=1e-6)
    assert grid.count.sum() == n
    again = CellAccumulator(0.5)
    again.add(x, y, depth, weight, weight)
    np.testing.assert_array_equal(again.grid(CRS33).depth_m, grid.depth_m)  # deterministic despite threads


def test_a_navigation_jump_is_refused_before_a_huge_grid_is_made() -> None:
    accumulator = CellAccumulator(0.5)
    # One ping a degree (111 km) away from the others: a 222,000 x 222,000-cell grid.
    accumulator.add(np.array([500_000.0, 611_000.0]), np.array([6_400_000.0, 6_511_000.0]), np.array([10.0, 10.0]),
                    np.ones(2), np.ones(2))
    with pytest.raises(DataError, match=r"the grid would be 222\d{3} x 222\d{3} cells of 0.5 m .* a navigation jump"):
        accumulator.grid(CRS33)


def test_points_at_non_finite_places_are_left_out() -> None:
    acc = CellAccumulator(1.0)
    x = np.array([0.5, np.nan, 1.5, 2.5])
    y = np.array([0.5, 0.5, np.inf, 0.5])
    z = np.array([10.0, 11.0, 12.0, np.nan])
    w = np.ones(4)
    acc.add(x, y, z, w, w)
    grid = acc.grid(CRS33)
    assert grid.count.sum() == 1 and np.nansum(grid.depth_m) == pytest.approx(10.0)


def test_sums_kept_on_disk_give_the_same_grid_to_the_bit(tmp_path) -> None:
    """The survey's reduce with its tiles on disk: lines merged in order give the grid of the
    in-memory sums to the last bit, with no tile held in memory between merges."""
    rng = np.random.default_rng(8)
    lines = []
    for k in range(4):  # overlapping strips across several tiles, at negative coordinates too
        x = rng.uniform(-300.0, 500.0, 20_000)
        y = rng.uniform(-100.0 + 60 * k, 100.0 + 60 * k, 20_000)
        lines.append(_points(list(zip(x, y, 20 + 0.01 * x + rng.normal(0, 0.1, x.size), rng.uniform(0.05, 1.0, x.size)))))
    spec = GridSpec(0.5)
    in_memory = WeightedFuser(WeightedOptions(), RunContext(crs=CRS33), spec)
    on_disk = WeightedFuser(WeightedOptions(), RunContext(crs=CRS33), spec)
    (tmp_path / "tiles").mkdir()
    (tmp_path / "tiles" / "9_9.npy").write_bytes(b"left by a stopped run")
    on_disk.keep_on_disk(tmp_path / "tiles")
    assert not (tmp_path / "tiles" / "9_9.npy").exists()
    for points in lines:
        line = WeightedFuser(WeightedOptions(), RunContext(crs=CRS33), spec)
        line.add(points)
        in_memory.merge(line)
        on_disk.merge(line)
    assert on_disk.accumulator.memory_bytes == 0
    assert on_disk.accumulator.tile_bytes == in_memory.accumulator.memory_bytes > 0
    assert len(list((tmp_path / "tiles").glob("*.npy"))) == len(in_memory.accumulator._tiles)
    a, b = in_memory.result(), on_disk.result()
    assert a.transform == b.transform
    for name in ("depth_m", "confidence", "count"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    # Points added straight into sums on disk are written back too.
    direct = WeightedFuser(WeightedOptions(), RunContext(crs=CRS33), spec)
    direct.keep_on_disk(tmp_path / "direct")
    for points in lines:
        direct.add(points)
    np.testing.assert_allclose(direct.result().depth_m, a.depth_m, rtol=1e-12, equal_nan=True)
    with pytest.raises(ValueError, match="holds tiles already"):
        direct.keep_on_disk(tmp_path / "again")


def test_sums_that_cannot_be_kept_on_disk_are_one_data_error(tmp_path, monkeypatch) -> None:
    fuser = WeightedFuser(WeightedOptions(), RunContext(crs=CRS33), GridSpec(1.0))
    fuser.keep_on_disk(tmp_path / "tiles")
    line = WeightedFuser(WeightedOptions(), RunContext(crs=CRS33), GridSpec(1.0))
    line.add(_points(POINTS))

    def full(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np, "save", full)
    with pytest.raises(DataError, match=r"tiles/0_0\.npy: could not keep the survey's sums there \(No space left on device\); set TMPDIR"):
        fuser.merge(line)
