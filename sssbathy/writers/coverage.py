"""``writers.coverage``: each line's swath footprint as a GeoJSON polygon layer in the output CRS."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from shapely.geometry import LineString, mapping

from sssbathy.atomic import atomic_path
from sssbathy.geojson import feature_collection, iso_utc
from sssbathy.options import OutputPath, StageOptions, option
from sssbathy.products import FusedGrid, LineProduct, RunSummary
from sssbathy.stages.base import RunContext, Writer


class CoverageOptions(StageOptions):
    path: OutputPath = option(description="GeoJSON file of line footprints", suffixes=(".geojson", ".json"))


class CoverageWriter(Writer):
    """Write each survey line's footprint (nadir gap excluded; file, pings, times, area) and its track.

    Features carry ``kind``: ``footprint`` (polygon) or ``track`` (the sonar's path, a line).

    The file declares the output CRS in a ``crs`` member (as QGIS and GDAL read it), since the
    coordinates are projected, not WGS84.
    """

    name = "writers.coverage"
    Options = CoverageOptions
    options: CoverageOptions

    def __init__(self, options: CoverageOptions, context: RunContext) -> None:
        super().__init__(options, context)
        self._features: list[dict[str, Any]] = []
        self._tracks: list[dict[str, Any]] = []

    def outputs(self) -> list[Path]:
        return [self.options.path]

    def write_line(self, product: LineProduct) -> None:
        swath = product.swath
        step = max(1, swath.n_pings // 500)  # the track decimated to at most ~500 vertices
        track = LineString(list(zip(swath.x[::step], swath.y[::step]))) if swath.n_pings > 1 else None
        if track is not None:
            self._tracks.append({"type": "Feature", "geometry": mapping(track),
                                 "properties": {"kind": "track", "line": product.index, "file": str(swath.source)}})
        self._features.append(
            {
                "type": "Feature",
                "geometry": mapping(product.footprint),
                "properties": {
                    "kind": "footprint",
                    "line": product.index,
                    "file": str(swath.source),
                    "pings": swath.n_pings,
                    "start": iso_utc(swath.time_s[0]),
                    "end": iso_utc(swath.time_s[-1]),
                    "area_m2": round(float(product.footprint.area), 1),
                    "points": product.points.count,
                },
            }
        )

    def finish(self, grid: FusedGrid | None, summary: RunSummary) -> list[Path]:
        collection = feature_collection("sssbathy coverage", self.context.crs, self._features + self._tracks)
        with atomic_path(self.options.path) as tmp:
            tmp.write_text(json.dumps(collection, indent=1))
        return [self.options.path]
