"""Running a validated pipeline: one line at a time through reader, sparse source, estimator, fuser, writers.

Only one line's data is held at a time (plus the fuser's per-cell sums and what writers keep),
so a survey of any number of lines runs in bounded memory.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import shapely
from pyproj import CRS, Transformer
from shapely.geometry import LineString, Point
from shapely.geometry.base import BaseGeometry
from shapely.ops import transform as shapely_transform

from sssbathy.crs import auto_crs, horizontal_crs
from sssbathy.errors import DataError
from sssbathy.estimators.sparse_interp import SparseInterpEstimator
from sssbathy.footprint import line_footprint
from sssbathy.geometry import place
from sssbathy.pipeline.config import Pipeline
from sssbathy.association import associate, concat_soundings
from sssbathy.products import LineProduct, RunSummary, Soundings, SparseDepth
from sssbathy.progress import Meter, progress
from sssbathy.stages.base import Estimator, Fuser, Reader, RunContext, SparseSource, Writer
from sssbathy.survey_check import SurveyCheck
from sssbathy.swath import Swath

log = logging.getLogger(__name__)


def run_pipeline(pipeline: Pipeline) -> RunSummary:
    """Run ``pipeline`` and return what it produced; writers clean up if anything fails."""
    context = RunContext(
        crs=horizontal_crs(pipeline.crs),  # positions are computed in the horizontal part of a compound CRS
        resolution_m=pipeline.resolution_m,
        settings=pipeline.settings,
        base_dir=pipeline.base_dir,
    )
    reader: Reader = pipeline.reader.cls(pipeline.reader.options, context)  # type: ignore[assignment]
    sparse: SparseSource = pipeline.sparse_depth.cls(pipeline.sparse_depth.options, context)  # type: ignore[assignment]
    estimator: Estimator = pipeline.estimator.cls(pipeline.estimator.options, context)  # type: ignore[assignment]
    writers: list[Writer] = [spec.cls(spec.options, context) for spec in pipeline.writers]  # type: ignore[misc]
    summary = RunSummary(grid=None)
    if context.crs is not None:
        context.aoi = _aoi_in(pipeline, context.crs)
    paths = reader.paths()
    if not paths:
        raise DataError(f"{pipeline.path}: the reader matched no files")
    started = time.perf_counter()
    try:
        # Pass 1: every line's soundings, so that each line can use the soundings of all lines
        # that cross it. Only the (small) soundings are kept, not the lines.
        sparse.select_lines(paths)
        all_soundings: list[Soundings] = []
        skipped: set[Path] = set()
        pings_of: dict[Path, int] = {}
        for path in progress(paths, desc="soundings", total=len(paths), unit="line"):
            swath = reader.read(path)
            pings_of[path] = swath.n_pings
            if context.crs is None:
                context.crs = auto_crs(swath.x, swath.y, swath.crs)
                log.info("output CRS: %s (%s)", context.crs.to_string(), context.crs.name)
                context.aoi = _aoi_in(pipeline, context.crs)
            swath = swath.to_crs(context.crs)
            if context.aoi is not None and not _may_touch(swath, context.aoi):
                log.info("%s: outside the area of interest, skipped", path)
                skipped.add(path)
                summary.skipped_lines.append(path)
                continue
            with _step(swath, f"soundings ({sparse.name})") as note:
                all_soundings.append(sparse.soundings(swath))
                note(f"{all_soundings[-1].count} soundings")
        survey_soundings = concat_soundings(all_soundings)
        log.info("%d soundings from %d lines", survey_soundings.count, len(all_soundings))
        summary.phase_seconds["soundings"] = time.perf_counter() - started
        # Built once the output CRS is known (it may be "auto", resolved from the first line).
        fuser: Fuser = pipeline.fuser.cls(pipeline.fuser.options, context)  # type: ignore[assignment]
        check = _survey_check(pipeline, estimator, context)
        kept = [path for path in paths if path not in skipped]
        line_of = {path: line for line, path in enumerate(kept)}  # position in all_soundings

        # Pass 2: estimate, place, fuse and write line by line; progress in pings, moved within a
        # line by the estimator.
        with Meter("lines", sum(pings_of[path] for path in kept), unit="ping", parts=len(kept)) as meter:
            for index, path in enumerate(paths):
                if path in skipped:
                    continue
                with meter.part(pings_of[path]):
                    swath = reader.read(path).to_crs(context.crs)
                    line = line_of[path]
                    product = process_line(index, swath, all_soundings[line], survey_soundings, estimator)
                    with _step(swath, f"fusion ({pipeline.fuser.cls.name})"):
                        fuser.add(product.points)
                    if check is not None:
                        others = all_soundings[:line] + all_soundings[line + 1:]
                        with _step(swath, "survey check"):
                            check.add_line(swath, SparseDepth(product.soundings, product.sparse_image), estimator, others)
                    for writer in writers:
                        writer.write_line(product)
                summary.lines.append(
                    {
                        "file": str(path),
                        "pings": swath.n_pings,
                        "dropped_pings": sum(swath.dropped_pings.values()),
                        "soundings": product.soundings.count,
                        "associated": product.sparse_image.count,
                        "points": product.points.count,
                        "footprint_m2": float(product.footprint.area),
                        "duration_s": swath.duration_s,
                    }
                )
                log.info(
                    "%s: %d pings, %d own soundings, %d associated, %d points placed", path, swath.n_pings,
                    product.soundings.count, product.sparse_image.count, product.points.count,
                )
        summary.phase_seconds["lines"] = time.perf_counter() - started - summary.phase_seconds["soundings"]
        summary.grid = fuser.result()
        if check is not None:
            checked = time.perf_counter()

            def lines_again() -> Iterator[tuple[Swath, SparseDepth]]:
                for line, path in enumerate(progress(kept, desc="survey check", total=len(kept), unit="line")):
                    swath = reader.read(path).to_crs(context.crs)
                    yield swath, SparseDepth(all_soundings[line], associate(swath, survey_soundings))

            summary.grid, summary.survey_check = check.finish(summary.grid, lines_again)
            summary.phase_seconds["survey check"] = time.perf_counter() - checked
        if summary.grid is not None and pipeline.crs is not None and pipeline.crs.is_compound:
            summary.grid.crs = pipeline.crs  # the outputs carry the vertical part too
        written = time.perf_counter()
        for writer in writers:
            summary.outputs.extend(writer.finish(summary.grid, summary))
        summary.phase_seconds["writing"] = time.perf_counter() - written
    except BaseException:
        for writer in writers:
            writer.abort()
        raise
    log.info("run finished in %.1f s", time.perf_counter() - started)
    return summary


def process_line(index: int, swath: Swath, soundings: Soundings, survey_soundings: Soundings, estimator: Estimator) -> LineProduct:
    """Associated sparse image, per-pixel estimate, placed points and footprint of one line (output CRS).

    Each step is logged (INFO, ``sssbathy run -v``) with what it made and how long it took.
    """
    with _step(swath, "association") as note:
        image = associate(swath, survey_soundings)
        note(f"{image.count} of the survey's {survey_soundings.count} soundings into its waterfall")
    with _step(swath, f"estimate ({estimator.name})") as note:
        estimate = estimator.estimate(swath, SparseDepth(soundings, image))
        estimated = int(np.isfinite(estimate.port_depth_m).sum() + np.isfinite(estimate.starboard_depth_m).sum())
        note(f"{estimated} of {2 * swath.port.size} pixels")
    with _step(swath, "placement") as note:
        points = place(swath, estimate)
        footprint = line_footprint(swath, estimate)
        note(f"{points.count} points, footprint {footprint.area:.0f} m^2")
    return LineProduct(index, swath, soundings, image, estimate, points, footprint)


@contextmanager
def _step(swath: Swath, name: str) -> Iterator[Callable[[str], None]]:
    """Log one step of a line: ``FILE: NAME: what it made (seconds)``."""
    said: list[str] = []
    started = time.perf_counter()
    yield said.append
    log.info("%s: %s: %s (%.2f s)", swath.source, name, "; ".join(said) or "done", time.perf_counter() - started)


def _survey_check(pipeline: Pipeline, estimator: Estimator, context: RunContext) -> SurveyCheck | None:
    """The survey check of a learned estimator's map (None for the baselines or ``survey_check: off``).

    The reference map is fused by a second fuser of the pipeline's own type and options, so the
    blend mixes two maps made the same way.
    """
    if pipeline.survey_check == "off" or not type(estimator).learned:
        return None
    reference = SparseInterpEstimator(SparseInterpEstimator.Options(), context)
    reference_fuser = None
    if pipeline.survey_check == "blend":
        reference_fuser = pipeline.fuser.cls(pipeline.fuser.options, context)  # type: ignore[assignment]
    return SurveyCheck(pipeline.survey_check, reference, reference_fuser)  # type: ignore[arg-type]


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
