"""writers.bag: GDAL reads the BAG back with both layers, elevation positive up, the CRS and the metadata."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import rasterio

import sssbathy.products as products
from sssbathy.pipeline import load_pipeline, run_pipeline


def test_bag_reads_back_in_gdal(pipeline_file: Path) -> None:
    overrides = ["writers.3.type=writers.bag", "writers.3.options.path=out/survey.bag",
                 "writers.0.options.uncertainty_path=out/uncertainty.tif"]
    summary = run_pipeline(load_pipeline(pipeline_file, overrides))
    out = pipeline_file.parent / "out"
    with rasterio.open(out / "survey.bag") as bag, rasterio.open(out / "uncertainty.tif") as tif:
        assert bag.driver == "BAG" and bag.count == 2 and bag.descriptions == ("elevation", "uncertainty")
        assert bag.nodata == 1_000_000.0
        assert bag.transform == summary.grid.transform and bag.shape == summary.grid.shape
        assert "UTM zone 33N" in bag.crs.to_wkt() and "Instantaneous Water Level height" in bag.crs.to_wkt()
        elevation, uncertainty = bag.read(1, masked=True), bag.read(2, masked=True)
        np.testing.assert_allclose(elevation.compressed(), -15.0, atol=1e-4)  # the flat seabed at 15 m depth
        np.testing.assert_allclose(uncertainty.filled(np.nan), tif.read(1, masked=True).filled(np.nan), rtol=1e-6)
        assert bag.tags().get("BagVersion")


def test_bag_written_in_row_blocks_holds_the_grid(pipeline_file: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Both layers are made and written a few rows at a time: the file holds the grid's own values."""
    monkeypatch.setattr(products, "ROW_BLOCK_CELLS", 1000)  # 256-row blocks: several for a 0.1 m grid
    summary = run_pipeline(load_pipeline(pipeline_file, ["grid.resolution_m=0.1", "writers.3.type=writers.bag",
                                                         "writers.3.options.path=out/survey.bag"]))
    grid = summary.grid
    assert len(products.row_blocks(grid.shape)) > 1
    has = (grid.count > 0) & np.isfinite(grid.depth_m)
    with rasterio.open(pipeline_file.parent / "out" / "survey.bag") as bag:
        np.testing.assert_array_equal(bag.read(1), np.where(has, -grid.depth_m, 1_000_000.0).astype(np.float32))
        np.testing.assert_array_equal(bag.read(2), np.where(has, grid.uncertainty_m, 1_000_000.0).astype(np.float32))
