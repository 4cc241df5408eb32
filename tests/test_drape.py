"""Draping: known depths on a flat terrain, and agreement with the simulator's own truth."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import rasterio
from affine import Affine

from sssbathy.drape import SEABED, WATER_COLUMN, drape_line
from sssbathy.geometry import slant_ranges
from sssbathy.raster import Raster
from tests.helpers import UTM33, flat_swath


def _flat_raster(tmp_path: Path, depth: float = 15.0) -> Raster:
    path = tmp_path / "flat.tif"
    data = np.full((400, 400), depth, dtype=np.float32)
    transform = Affine(0.5, 0, 499_900.0, 0, -0.5, 6_400_100.0)
    with rasterio.open(path, "w", driver="GTiff", height=400, width=400, count=1, dtype="float32", crs=UTM33, transform=transform) as dst:
        dst.write(data, 1)
    return Raster.open(path)


@pytest.mark.parametrize("heading, pitch", [(0.0, 0.0), (90.0, 5.0), (200.0, -8.0)])
def test_flat_terrain_gives_its_depth_everywhere(tmp_path: Path, heading: float, pitch: float) -> None:
    swath = flat_swath(pings=20, samples=300, slant_range_m=40.0, altitude_m=10.0, sensor_depth_m=5.0,
                       heading_deg=heading, pitch_deg=pitch)
    draped = drape_line(swath, _flat_raster(tmp_path))
    r = slant_ranges(swath)
    vertical = 10.0 / np.cos(np.radians(pitch))
    for side in ("port", "starboard"):
        code = draped.code[side]
        # The water column ends at the first return, r = dz / cos(pitch) (within the 5 cm ground step).
        assert (code[r < vertical - 0.05] == WATER_COLUMN).all()
        assert not (code[r > vertical + 0.05] == WATER_COLUMN).any()
        seabed = code == SEABED
        assert seabed.sum() > 0.6 * seabed.size
        np.testing.assert_allclose(draped.depth_m[side][seabed], 15.0, atol=1e-5)
        # Each seabed point is at its pixel's slant range from the sonar.
        d3 = np.sqrt((draped.x[side] - swath.x[:, None]) ** 2 + (draped.y[side] - swath.y[:, None]) ** 2 + 10.0**2)
        np.testing.assert_allclose(d3[seabed], r[seabed], atol=0.02)


def test_outside_terrain_is_no_seabed(tmp_path: Path) -> None:
    swath = flat_swath(pings=5, x0=500_095.0, y0=6_400_000.0, slant_range_m=40.0)  # starboard runs off the raster
    draped = drape_line(swath, _flat_raster(tmp_path))
    assert (draped.code["starboard"][:, -50:] == 3).all()
    assert np.isnan(draped.depth_m["starboard"][:, -50:]).all()
