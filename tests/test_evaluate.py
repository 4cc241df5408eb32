"""sssbathy evaluate against hand-computed rasters."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import rasterio
from affine import Affine
from click.testing import CliRunner

from sssbathy.cli.main import cli
from sssbathy.evaluate import load_comparison, metrics

CRS = "EPSG:32633"


def _write(path: Path, data: np.ndarray, cell: float, x0: float = 500_000.0, y1: float = 6_400_010.0, nodata: float = -9999.0) -> Path:
    with rasterio.open(path, "w", driver="GTiff", height=data.shape[0], width=data.shape[1], count=1, dtype="float32",
                       crs=CRS, transform=Affine(cell, 0, x0, 0, -cell, y1), nodata=nodata) as dst:
        dst.write(np.where(np.isfinite(data), data, nodata).astype(np.float32), 1)
    return path


@pytest.fixture
def rasters(tmp_path: Path) -> tuple[Path, Path, Path]:
    # Truth at 0.5 m: a 4 x 4 block of 10 m with one 2 x 2 block (one 1 m cell) at 12 m.
    truth = np.full((4, 4), 10.0)
    truth[:2, :2] = 12.0
    # Estimate at 1 m (2 x 2): errors +0.5, -0.5, +1.0 and one cell without estimate.
    estimate = np.array([[12.5, 9.5], [11.0, np.nan]])
    confidence = np.array([[100.0, 4.0], [1.0, np.nan]])  # sigma 0.1, 0.5, 1.0
    return (_write(tmp_path / "depth.tif", estimate, 1.0), _write(tmp_path / "truth.tif", truth, 0.5),
            _write(tmp_path / "conf.tif", confidence, 1.0))


def test_metrics_by_hand(rasters) -> None:
    depth, truth, conf = rasters
    m = metrics(load_comparison(depth, truth, conf))
    assert m["cells"] == 3
    assert m["mae_m"] == pytest.approx((0.5 + 0.5 + 1.0) / 3)
    assert m["rmse_m"] == pytest.approx(np.sqrt((0.25 + 0.25 + 1.0) / 3))
    assert m["median_abs_m"] == pytest.approx(0.5)
    assert m["bias_m"] == pytest.approx((0.5 - 0.5 + 1.0) / 3)
    assert m["coverage_share"] == pytest.approx(0.75) and m["coverage_area_m2"] == pytest.approx(3.0)
    # Truth averaged over each 1 m cell: the 12 m block exactly fills the top-left cell.
    assert m["mae_highest_sigma_decile_m"] == pytest.approx(1.0) and m["mae_lowest_sigma_decile_m"] == pytest.approx(0.5)


def test_truth_in_another_crs(tmp_path: Path, rasters) -> None:
    depth, _, _ = rasters
    # The same flat 10 m truth, but in WGS84 degrees covering the area generously.
    from pyproj import Transformer

    lon, lat = Transformer.from_crs(CRS, 4326, always_xy=True).transform(500_001.0, 6_400_009.0)
    data = np.full((200, 200), 10.0, dtype=np.float32)
    path = tmp_path / "geo.tif"
    with rasterio.open(path, "w", driver="GTiff", height=200, width=200, count=1, dtype="float32", crs="EPSG:4326",
                       transform=Affine(1e-6, 0, lon - 1e-4, 0, -1e-6, lat + 1e-4)) as dst:
        dst.write(data, 1)
    m = metrics(load_comparison(depth, path))
    assert m["cells"] == 3 and m["mae_m"] == pytest.approx((2.5 + 0.5 + 1.0) / 3, abs=1e-4)


def test_cli_writes_png_and_json(rasters, tmp_path: Path) -> None:
    depth, truth, conf = rasters
    result = CliRunner().invoke(cli, ["evaluate", str(depth), "--truth", str(truth), "--confidence", str(conf), "--out", str(tmp_path / "ev")])
    assert result.exit_code == 0, result.output
    assert "MAE              0.667 m" in result.stdout
    doc = json.loads((tmp_path / "ev" / "evaluation.json").read_text())
    assert doc["cells"] == 3 and (tmp_path / "ev" / "evaluation.png").stat().st_size > 10_000
    missing = CliRunner().invoke(cli, ["evaluate", str(depth), "--truth", str(tmp_path / "nope.tif")])
    assert missing.exit_code == 2  # click: the path does not exist
