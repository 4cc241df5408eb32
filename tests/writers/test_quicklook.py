"""The quicklook: a large grid is drawn from block means, whose values are checked against hand sums."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from affine import Affine
from pyproj import CRS

from sssbathy import plots
from sssbathy.plots import block_mean, plot_quicklook
from sssbathy.products import FusedGrid


def test_block_means_of_the_finite_cells_partial_blocks_included() -> None:
    values = np.array([[1.0, 2.0, 3.0, np.nan, 5.0],
                       [3.0, np.nan, np.nan, np.nan, 7.0],
                       [9.0, 9.0, np.nan, np.nan, np.nan]], dtype=np.float32)
    out = block_mean(values, 2)
    expected = np.array([[2.0, 3.0, 6.0],  # (1+2+3)/3, 3/1, (5+7)/2
                         [9.0, np.nan, np.nan]])
    np.testing.assert_allclose(out, expected, rtol=0, atol=1e-6)
    assert out.shape == (2, 3) and out.dtype == np.float32


def _grid(rows: int, cols: int) -> FusedGrid:
    y, x = np.mgrid[0:rows, 0:cols]
    depth = (20.0 + 0.01 * x + 0.02 * y).astype(np.float32)
    depth[: rows // 4, : cols // 4] = np.nan
    confidence = np.where(np.isfinite(depth), 25.0, np.nan).astype(np.float32)
    return FusedGrid(depth, confidence, np.isfinite(depth).astype(np.float32), Affine(0.5, 0, 500000.0, 0, -0.5, 6500000.0),
                     CRS.from_epsg(32633), 0.5)


def test_a_grid_larger_than_the_panels_is_drawn_from_block_means(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Drawn at blocks of 3 cells (a 50-cell limit on a 120 x 140 grid): the image is made, and what
    is drawn is the block means over the grid's own extent."""
    monkeypatch.setattr(plots, "QUICKLOOK_MAX_CELLS", 50)
    drawn: list[tuple[np.ndarray, list[float]]] = []
    original = plots.plt.Axes.imshow

    def recording(ax, data, *args, **kwargs):  # type: ignore[no-untyped-def]
        drawn.append((np.asarray(data), kwargs["extent"]))
        return original(ax, data, *args, **kwargs)

    monkeypatch.setattr(plots.plt.Axes, "imshow", recording)
    grid = _grid(120, 140)
    plot_quicklook(grid, [], [], tmp_path / "q.png", "test")
    assert (tmp_path / "q.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    depth = drawn[1][0]  # hillshade, depth, uncertainty
    assert depth.shape == (40, 47)
    np.testing.assert_allclose(depth[10, 10], np.nanmean(grid.depth_m[30:33, 30:33]), atol=1e-5)
    np.testing.assert_allclose(drawn[2][0][10, 10], 0.2, atol=1e-6)  # 1 / sqrt(25)
    assert drawn[1][1][0] == 500000.0 and drawn[1][1][3] == 6500000.0  # the same north-west corner
    np.testing.assert_allclose(drawn[1][1][1], 500000.0 + 47 * 1.5)  # 47 blocks of 1.5 m


def test_a_small_grid_is_drawn_cell_for_cell(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    drawn: list[np.ndarray] = []
    original = plots.plt.Axes.imshow
    monkeypatch.setattr(plots.plt.Axes, "imshow", lambda ax, data, *a, **k: drawn.append(np.asarray(data)) or original(ax, data, *a, **k))
    grid = _grid(30, 40)
    plot_quicklook(grid, [], [], tmp_path / "q.png")
    np.testing.assert_array_equal(drawn[1], grid.depth_m.astype(np.float64))
