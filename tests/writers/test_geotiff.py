"""writers.geotiff: COG layout, the uncertainty band against hand-computed values, count, elevation, vertical CRS."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import rasterio
from rio_cogeo.cogeo import cog_validate

from sssbathy.errors import ConfigError
from sssbathy.estimators.flat import FlatEstimator
from sssbathy.pipeline import load_pipeline, run_pipeline
from sssbathy.pipeline.config import StageSpec
from sssbathy.products import DepthEstimate, SparseDepth
from sssbathy.swath import Swath

SIGMA_BY_LINE = {"line_01.npz": 0.1, "line_02.npz": 0.2}


class KnownSigmaEstimator(FlatEstimator):
    """The flat seabed (15 m on the test survey) with a constant sigma per line."""

    def estimate(self, swath: Swath, sparse: SparseDepth) -> DepthEstimate:
        flat = super().estimate(swath, sparse)
        sigma = np.full(flat.port_depth_m.shape, SIGMA_BY_LINE[Path(swath.source).name], np.float32)
        return DepthEstimate(flat.port_depth_m, flat.starboard_depth_m, sigma, sigma.copy())


def _run(pipeline_file: Path, overrides: list[str]):
    pipeline = load_pipeline(pipeline_file, ["writers.0.options.uncertainty_path=out/uncertainty.tif", *overrides])
    pipeline.estimator = StageSpec("estimator", KnownSigmaEstimator, KnownSigmaEstimator.Options())
    return run_pipeline(pipeline)


def test_uncertainty_band_against_hand_computed_cells(pipeline_file: Path) -> None:
    summary = _run(pipeline_file, [])
    out = pipeline_file.parent / "out"
    with rasterio.open(out / "uncertainty.tif") as src, rasterio.open(out / "count.tif") as count_src:
        sigma = src.read(1, masked=True)
        assert src.units == ("m",) and src.nodata == -9999.0
        count = count_src.read(1)
        assert count_src.dtypes == ("uint32",) and count_src.nodata == 0
    # A cell only one line reaches has that line's sigma; a cell both reach, with n1 and n2
    # estimates, 1 / sqrt((n1 / 0.1^2 + n2 / 0.2^2) / (n1 + n2)). The footprints are rebuilt
    # from the count of each line alone.
    alone = {}
    for name in SIGMA_BY_LINE:
        single = pipeline_file.parent / f"{name}.yaml"
        single.write_text(pipeline_file.read_text().replace("lines/*.npz", f"lines/{name}"))
        pipeline = load_pipeline(single, [f"writers.0.options.count_path=out/count_{name}.tif", "writers.0.options.confidence_path=null",
                                          f"writers.0.options.depth_path=out/depth_{name}.tif", f"writers.1.options.path=out/p_{name}.ply",
                                          f"writers.2.options.path=out/c_{name}.geojson", "grid.aoi=" + _box(summary.grid)])
        pipeline.estimator = StageSpec("estimator", KnownSigmaEstimator, KnownSigmaEstimator.Options())
        run_pipeline(pipeline)
        with rasterio.open(out / f"count_{name}.tif") as src:
            alone[name] = src.read(1).astype(float)
            assert src.transform == summary.grid.transform and src.shape == summary.grid.shape
    n1, n2 = alone["line_01.npz"], alone["line_02.npz"]
    np.testing.assert_array_equal(n1 + n2, count)
    with np.errstate(invalid="ignore", divide="ignore"):
        expected = 1.0 / np.sqrt((n1 / 0.1**2 + n2 / 0.2**2) / (n1 + n2))
    both = (n1 > 0) & (n2 > 0)
    assert both.sum() > 50 and ((n1 > 0) & (n2 == 0)).sum() > 50
    np.testing.assert_allclose(sigma.filled(np.nan)[count > 0], expected[count > 0], rtol=1e-5)
    np.testing.assert_allclose(sigma[(n1 > 0) & (n2 == 0)], 0.1, rtol=1e-6)


def _box(grid) -> str:
    west, north = grid.transform.c, grid.transform.f
    east, south = west + grid.shape[1] * grid.resolution_m, north - grid.shape[0] * grid.resolution_m
    return f"POLYGON (({west} {south}, {east} {south}, {east} {north}, {west} {north}, {west} {south}))"


def test_rasters_are_valid_cogs_with_overviews(pipeline_file: Path) -> None:
    _run(pipeline_file, ["grid.resolution_m=0.1"])  # 1,000 x 1,000 cells: big enough for overviews
    for name in ("depth", "uncertainty", "confidence", "count"):
        path = pipeline_file.parent / "out" / f"{name}.tif"
        valid, errors, warnings = cog_validate(str(path), quiet=True)
        assert valid, (name, errors, warnings)
        with rasterio.open(path) as src:
            assert src.tags(ns="IMAGE_STRUCTURE").get("LAYOUT") == "COG"
            assert src.overviews(1), name
            assert "water surface at survey time" in src.tags()["SSSBATHY_VERTICAL_REFERENCE"]
    _run(pipeline_file, ["writers.0.options.layout=tiled"])
    with rasterio.open(pipeline_file.parent / "out" / "depth.tif") as src:
        assert src.tags(ns="IMAGE_STRUCTURE").get("LAYOUT") != "COG"


def test_elevation_up(pipeline_file: Path) -> None:
    _run(pipeline_file, ["writers.0.options.elevation_up=true"])
    with rasterio.open(pipeline_file.parent / "out" / "depth.tif") as src:
        elevation = src.read(1, masked=True)
        assert src.tags(1)["POSITIVE"] == "up" and "positive up" in src.descriptions[0]
    np.testing.assert_allclose(elevation.compressed(), -15.0, atol=1e-4)


def test_vertical_crs_must_point_the_way_the_values_do(pipeline_file: Path) -> None:
    with pytest.raises(ConfigError) as info:
        load_pipeline(pipeline_file, ["crs=EPSG:32633+5703"])  # NAVD88 height (up), depth written (down)
    assert any("vertical axis pointing up" in p and "EPSG:5831" in p for p in info.value.problems)
    with pytest.raises(ConfigError):
        load_pipeline(pipeline_file, ["crs=EPSG:32633+5831", "writers.0.options.elevation_up=true"])
    summary = _run(pipeline_file, ["crs=EPSG:32633+5831"])  # Instantaneous Water Level depth: what the values are
    assert summary.grid.crs.is_compound
    with rasterio.open(pipeline_file.parent / "out" / "depth.tif") as src:
        assert src.crs.to_epsg() in (32633, None)
        assert "Instantaneous Water Level depth" in src.crs.to_wkt()


@pytest.mark.parametrize("layout", ["cog", "tiled"])
def test_rasters_written_in_row_blocks_are_the_grid(pipeline_file: Path, monkeypatch: pytest.MonkeyPatch, layout: str) -> None:
    """Each band is made and written a few rows at a time: the files hold the grid's own values
    (nodata where no estimate), with the tags, units and descriptions, whatever the block size."""
    import sssbathy.products as products
    import sssbathy.writers.geotiff as geotiff

    monkeypatch.setattr(products, "ROW_BLOCK_CELLS", 1000)  # 256-row blocks: several for a 0.1 m grid
    summary = _run(pipeline_file, ["grid.resolution_m=0.1", f"writers.0.options.layout={layout}"])
    grid = summary.grid
    assert len(products.row_blocks(grid.shape)) > 1
    has = (grid.count > 0) & np.isfinite(grid.depth_m)
    expected = {"depth": np.where(has, grid.depth_m, -9999.0), "uncertainty": np.where(has, grid.uncertainty_m, -9999.0),
                "confidence": np.where(has, grid.confidence, -9999.0), "count": np.where(has, grid.count, 0)}
    for name, values in expected.items():
        with rasterio.open(pipeline_file.parent / "out" / f"{name}.tif") as src:
            np.testing.assert_array_equal(src.read(1), values.astype(src.dtypes[0]), err_msg=name)
            assert src.transform == grid.transform and src.crs == grid.crs
            assert src.tags()["SSSBATHY_PRODUCT"] == name and src.descriptions[0] == geotiff.BANDS[name][0]
            assert src.units[0] == geotiff.BANDS[name][1]
            assert (src.tags(ns="IMAGE_STRUCTURE").get("LAYOUT") == "COG") == (layout == "cog")
