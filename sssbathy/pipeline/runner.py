"""Running a validated pipeline: one line at a time through reader, sparse source, estimator, fuser, writers.

Only one line's data is held at a time (plus the fuser's per-cell sums and what writers keep),
so a survey of any number of lines runs in bounded memory.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

import shapely
from pyproj import CRS, Transformer
from shapely.geometry import LineString, Point
from shapely.geometry.base import BaseGeometry
from shapely.ops import transform as shapely_transform

from sssbathy.crs import auto_crs
from sssbathy.errors import DataError
from sssbathy.footprint import line_footprint
from sssbathy.geometry import place
from sssbathy.pipeline.config import Pipeline
from sssbathy.products import LineProduct, RunSummary
from sssbathy.progress import progress
from sssbathy.stages.base import Estimator, Fuser, Reader, RunContext, SparseSource, Writer
from sssbathy.swath import Swath

log = logging.getLogger(__name__)


def run_pipeline(pipeline: Pipeline) -> RunSummary:
    """Run ``pipeline`` and return what it produced; writers clean up if anything fails."""
    context = RunContext(
        crs=pipeline.crs,
        resolution_m=pipeline.resolution_m,
        settings=pipeline.settings,
        base_dir=pipeline.base_dir,
    )
    reader: Reader = pipeline.reader.cls(pipeline.reader.options, context)  # type: ignore[assignment]
    sparse: SparseSource = pipeline.sparse_depth.cls(pipeline.sparse_depth.options, context)  # type: ignore[assignment]
    estimator: Estimator = pipeline.estimator.cls(pipeline.estimator.options, context)  # type: ignore[assignment]
    writers: list[Writer] = [spec.cls(spec.options, context) for spec in pipeline.writers]  # type: ignore[misc]
    fuser: Fuser | None = None
    summary = RunSummary(grid=None)
    paths = reader.paths()
    if not paths:
        raise DataError(f"{pipeline.path}: the reader matched no files")
    started = time.perf_counter()
    try:
        for index, path in enumerate(progress(paths, desc="lines", total=len(paths), unit="line")):
            swath = reader.read(path)
            if context.crs is None:
                context.crs = auto_crs(swath.x, swath.y, swath.crs)
                log.info("output CRS: %s (%s)", context.crs.to_string(), context.crs.name)
            if fuser is None:
                context.aoi = _aoi_in(pipeline, context.crs)
                fuser = pipeline.fuser.cls(pipeline.fuser.options, context)  # type: ignore[assignment]
            swath = swath.to_crs(context.crs)
            if context.aoi is not None and not _may_touch(swath, context.aoi):
                log.info("%s: outside the area of interest, skipped", path)
                summary.skipped_lines.append(path)
                continue
            product = process_line(index, swath, sparse, estimator)
            fuser.add(product.points)  # type: ignore[union-attr]
            for writer in writers:
                writer.write_line(product)
            summary.lines.append(
                {
                    "file": str(path),
                    "pings": swath.n_pings,
                    "soundings": product.soundings.count,
                    "points": product.points.count,
                    "footprint_m2": float(product.footprint.area),
                    "duration_s": swath.duration_s,
                }
            )
            log.info(
                "%s: %d pings, %d soundings, %d points placed", path, swath.n_pings,
                product.soundings.count, product.points.count,
            )
        summary.grid = fuser.result() if fuser is not None else None
        for writer in writers:
            summary.outputs.extend(writer.finish(summary.grid, summary))
    except BaseException:
        for writer in writers:
            writer.abort()
        raise
    log.info("run finished in %.1f s", time.perf_counter() - started)
    return summary


def process_line(index: int, swath: Swath, sparse: SparseSource, estimator: Estimator) -> LineProduct:
    """Soundings, per-pixel estimate, placed points and footprint of one line (in the output CRS)."""
    soundings = sparse.soundings(swath)
    estimate = estimator.estimate(swath, soundings)
    points = place(swath, estimate)
    footprint = line_footprint(swath, estimate)
    return LineProduct(index, swath, soundings, estimate, points, footprint)


def _aoi_in(pipeline: Pipeline, crs: CRS) -> BaseGeometry | None:
    if pipeline.aoi is None:
        return None
    if pipeline.aoi_crs is None or pipeline.aoi_crs == crs:
        return pipeline.aoi
    transformer = Transformer.from_crs(pipeline.aoi_crs, crs, always_xy=True)
    return shapely_transform(transformer.transform, pipeline.aoi)


def _may_touch(swath: Swath, aoi: BaseGeometry) -> bool:
    """Cheap test before processing: does the track, widened by the slant range, reach the AOI?"""
    track = LineString(list(zip(swath.x, swath.y))) if swath.n_pings > 1 else Point(swath.x[0], swath.y[0])
    reach = float(swath.slant_range_m.max())
    return shapely.intersects(track.buffer(reach), aoi)
