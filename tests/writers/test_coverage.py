"""writers.coverage: footprints of turning and self-crossing lines are valid MultiPolygons, tracks their own layer."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import shapely

from sssbathy.estimators.flat import FlatEstimator, FlatOptions
from sssbathy.footprint import line_footprint
from sssbathy.geometry import place
from sssbathy.pipeline import load_pipeline, run_pipeline
from sssbathy.products import SparseDepth
from sssbathy.sparse.altimeter import AltimeterOptions, AltimeterSource
from sssbathy.stages.base import RunContext
from sssbathy.writers.coverage import valid_multipolygon
from tests.helpers import UTM33, flat_swath, read_layer


def _track(kind: str, pings: int = 400):
    """A line that turns back on itself (a tight U-turn) or loops across its own track."""
    base = flat_swath(pings=pings, samples=200, slant_range_m=40.0)
    t = np.linspace(0.0, 1.0, pings)
    if kind == "u-turn":  # 60 m north, a half circle of 8 m radius (inside the 40 m swath), 60 m back south
        angle = np.pi * np.clip((t - 0.4) / 0.2, 0, 1)
        y = np.where(t < 0.4, t / 0.4 * 60, np.where(t > 0.6, (1 - t) / 0.4 * 60, 60 + 8 * np.sin(angle)))
        x = np.where(t < 0.4, 0.0, np.where(t > 0.6, 16.0, 8 - 8 * np.cos(angle)))
    else:  # a loop of 15 m radius whose track crosses itself
        angle = 2.4 * np.pi * t
        x, y = 15 * np.sin(angle) + 30 * t, 15 * (1 - np.cos(angle))
    heading = np.degrees(np.arctan2(np.gradient(x), np.gradient(y))) % 360
    return replace(base, x=base.x[0] + x, y=base.y[0] + y, heading_deg=heading)


@pytest.mark.parametrize("kind", ["u-turn", "loop"])
def test_footprints_of_turning_and_crossing_lines_are_valid(kind: str) -> None:
    swath = _track(kind)
    context = RunContext(crs=UTM33)
    soundings = AltimeterSource(AltimeterOptions(), context).soundings(swath)
    estimate = FlatEstimator(FlatOptions(), context).estimate(swath, SparseDepth(soundings, None))  # type: ignore[arg-type]
    footprint = valid_multipolygon(line_footprint(swath, estimate))
    assert footprint.geom_type == "MultiPolygon" and footprint.is_valid and not footprint.is_empty
    # It covers the seabed the line saw: the placed points lie in it (0.5 m simplification aside),
    # but for where a tight turn folds the strip between each ping's nearest and farthest pixel.
    placed = place(swath, estimate)
    inside = shapely.covers(footprint.buffer(0.6), shapely.points(placed.x[::97], placed.y[::97]))
    assert inside.mean() > 0.98


def test_nested_shells_are_merged() -> None:
    outer = shapely.box(0, 0, 10, 10)
    inner = shapely.box(2, 2, 4, 4)
    bad = shapely.MultiPolygon([outer, inner])  # a polygon inside another: invalid ("nested shells")
    assert not bad.is_valid
    fixed = valid_multipolygon(bad)
    assert fixed.is_valid and fixed.geom_type == "MultiPolygon" and fixed.area == pytest.approx(100.0)
    collection = shapely.GeometryCollection([outer, shapely.LineString([(20, 0), (30, 0)])])
    assert valid_multipolygon(collection).area == pytest.approx(100.0)


def test_coverage_layers_of_a_crossing_survey(pipeline_file: Path) -> None:
    run_pipeline(load_pipeline(pipeline_file))
    out = pipeline_file.parent / "out" / "coverage.gpkg"
    _, footprints, attributes = read_layer(out, "footprints")
    _, tracks, _ = read_layer(out, "tracks")
    assert all(g.is_valid and g.geom_type == "MultiPolygon" for g in footprints)
    assert [g.geom_type for g in tracks] == ["LineString"] * 2 and list(attributes["line"]) == [0, 1]
