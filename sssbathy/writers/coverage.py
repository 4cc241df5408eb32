"""``writers.coverage``: each line's swath footprint and track, as GeoPackage or GeoJSON layers."""

from __future__ import annotations

from pathlib import Path

import shapely
from shapely.geometry import LineString, MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry

from sssbathy.timestamps import iso_utc
from sssbathy.options import OutputPath, StageOptions, option
from sssbathy.products import FusedGrid, LineProduct, RunSummary
from sssbathy.stages.base import RunContext, Writer
from sssbathy.vector import VECTOR_SUFFIXES, Layer, layer_paths, write_layers


class CoverageOptions(StageOptions):
    path: OutputPath = option(
        description="line footprints and tracks: a GeoPackage (.gpkg, two layers) or RFC 7946 GeoJSON (.geojson, WGS 84; "
        "the tracks in <stem>.tracks.geojson beside it)", suffixes=VECTOR_SUFFIXES)


class CoverageWriter(Writer):
    """Write each survey line's footprint (nadir gap excluded; file, pings, times, area) and its track.

    Two layers, each of one geometry type: ``footprints`` (valid MultiPolygons) and ``tracks``
    (the sonar's path as a LineString, decimated to about 500 vertices). A GeoPackage keeps the
    output CRS; GeoJSON is WGS 84 longitude / latitude, as RFC 7946 requires.
    """

    name = "writers.coverage"
    Options = CoverageOptions
    options: CoverageOptions

    def __init__(self, options: CoverageOptions, context: RunContext) -> None:
        super().__init__(options, context)
        self._footprints = Layer("footprints", "MultiPolygon")
        self._tracks = Layer("tracks", "LineString")

    def outputs(self) -> list[Path]:
        return layer_paths(self.options.path, [self._footprints.name, self._tracks.name])

    def line_record(self, product: LineProduct) -> LineProduct:
        return product.without_images()

    def write_line(self, product: LineProduct) -> None:
        swath = product.swath
        common = {"line": product.index, "file": str(swath.source), "pings": swath.n_pings,
                  "start": iso_utc(swath.time_s[0]), "end": iso_utc(swath.time_s[-1])}
        footprint = valid_multipolygon(product.footprint)
        if not footprint.is_empty:
            self._footprints.add(footprint, **common, area_m2=round(float(footprint.area), 1), points=product.points_placed)
        if swath.n_pings > 1:
            step = max(1, swath.n_pings // 500)
            self._tracks.add(LineString(list(zip(swath.x[::step], swath.y[::step]))), **common)

    def finish(self, grid: FusedGrid | None, summary: RunSummary) -> list[Path]:
        return write_layers(self.options.path, [self._footprints, self._tracks], self.context.crs)


def valid_multipolygon(geometry: BaseGeometry) -> MultiPolygon:
    """The polygonal part of ``geometry`` as one valid MultiPolygon.

    A footprint built from a turning or crossing line can come out as polygons nested in one
    another or touching along an edge, which is an invalid MultiPolygon ("nested shells"); its
    polygons are merged, and stray lines or points of a collection are dropped.
    """
    # Each part is made valid on its own, then all are merged: made valid as a whole, a polygon
    # nested in another would become a hole, but for coverage both are seabed that was seen.
    polygons = [piece for part in shapely.get_parts(geometry) for piece in shapely.get_parts(shapely.make_valid(part))
                if isinstance(piece, Polygon)]
    if not polygons:
        return MultiPolygon()
    merged = shapely.union_all(polygons)
    return merged if isinstance(merged, MultiPolygon) else MultiPolygon([merged] if isinstance(merged, Polygon) else [])
