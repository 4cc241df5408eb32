"""Running a validated pipeline, in two phases: the survey, then its lines as independent tasks.

1. **Survey** (:mod:`sssbathy.pipeline.survey`): every input file read once, the output CRS and
   AOI resolved, every line's soundings measured, each line kept as a working copy; the files are
   tasks on the chosen executor too (the bottom tracker's soundings take a second a line).
2. **Lines** (:mod:`sssbathy.pipeline.lines`): each line associated with all soundings,
   estimated, placed and fused into a fuser of its own (and checked, for a learned estimator),
   on the chosen executor (:mod:`sssbathy.pipeline.executors`); the results are merged into the
   survey's fuser and handed to the writers in line order, so every executor gives the same grid.
3. **Finish**: the survey check's blend (its reference map made the same way, only when needed),
   then each writer's outputs.

Only one line's data is held per worker (plus the fusers' per-cell sums and what writers keep),
so a survey of any number of lines runs in bounded memory; the survey's own sums, merged here,
are kept in a scratch folder (:meth:`Fuser.keep_on_disk`), a tile at a time in memory.
"""

from __future__ import annotations

import json
import logging
import shutil
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import shapely
from pyproj import CRS, Transformer
from shapely.geometry.base import BaseGeometry

from sssbathy.atomic import finish_interrupted_sets, output_set, outputs_held
from sssbathy.crs import horizontal_crs
from sssbathy.errors import DataError
from sssbathy.pipeline.config import Pipeline
from sssbathy.pipeline.executors import Execution, Executor, make_executor, resolve_auto
from sssbathy.pipeline.lines import LineFailure, LineResult, LineStages, reference_line, run_line, run_line_or_failure, takes_lines
from sssbathy.pipeline.resume import WorkFolder, one_run_at_a_time
from sssbathy.pipeline.steps import step
from sssbathy.pipeline.survey import build_survey
from sssbathy.products import RunSummary
from sssbathy.progress import Meter
from sssbathy.stages.base import Fuser, GridSpec, Reader, RunContext, SparseSource, Writer
from sssbathy.survey_check import SurveyCheck

log = logging.getLogger(__name__)

WORK_FOLDER = ".sssbathy-work"
"""Beside the pipeline file: the default work folder (sssbathy.pipeline.resume)."""


def run_pipeline(pipeline: Pipeline, execution: Execution | None = None) -> RunSummary:
    """Run ``pipeline`` (its lines where ``execution``, else the pipeline's ``execution`` block,
    says) and return what it produced; writers clean up if anything fails."""
    execution = execution or pipeline.execution
    context = RunContext(
        crs=horizontal_crs(pipeline.crs),  # positions are computed in the horizontal part of a compound CRS
        settings=pipeline.settings,
        base_dir=pipeline.base_dir,
    )
    reader: Reader = pipeline.reader.cls(pipeline.reader.options, context)  # type: ignore[assignment]
    sparse: SparseSource = pipeline.sparse_depth.cls(pipeline.sparse_depth.options, context)  # type: ignore[assignment]
    estimator_cls = pipeline.estimator.cls
    writers: list[Writer] = [spec.cls(spec.options, context) for spec in pipeline.writers]  # type: ignore[misc]
    summary = RunSummary(grid=None)
    outputs = [path for writer in writers for path in writer.outputs()]
    for folder in sorted({path.parent for path in outputs}):
        if folder.is_dir():
            finish_interrupted_sets(folder)  # a run killed while putting its outputs in place
    paths = reader.paths()
    if not paths:
        raise DataError(f"{pipeline.path}: the reader matched no files")
    started = time.perf_counter()
    try:
        with outputs_held(outputs), _work_folder(pipeline, execution) as folder, one_run_at_a_time(folder), \
                tempfile.TemporaryDirectory(prefix="sssbathy-tiles-") as scratch:
            work = WorkFolder(folder, pipeline.settings, execution.resume)
            grid = GridSpec(pipeline.resolution_m, max_cells=pipeline.max_grid_cells)  # its AOI: the survey's
            chosen = "dask" if execution.scheduler and execution.executor == "auto" else \
                resolve_auto(execution.executor, execution.workers, len(paths))  # a scheduler means dask
            with make_executor(chosen, execution.workers, execution.scheduler) as executor:
                if executor.name != "local":
                    log.info("survey and lines on %s (%s workers)", executor.name, getattr(executor, "workers", "?"))
                survey = build_survey(reader, sparse, context, paths, work, grid, lambda crs: _aoi_in(pipeline, crs),
                                      skip_bad=execution.on_error == "skip", executor=executor)
                summary.skipped_lines.extend(survey.skipped)
                summary.failed_lines.extend(survey.failed)
                summary.phase_seconds["soundings"] = time.perf_counter() - started
                check_on = pipeline.survey_check != "off" and bool(getattr(estimator_cls, "learned", False))
                stages = LineStages(
                    context=context, survey=survey,
                    estimator=(estimator_cls, pipeline.estimator.options),
                    fuser=(pipeline.fuser.cls, pipeline.fuser.options),
                    writers=[(spec.cls, spec.options) if takes_lines(spec.cls) else None for spec in pipeline.writers],
                    check=check_on,
                )
                fuser = stages.new_fuser()
                # The survey's sums grow with its area: on this machine's disk (TMPDIR), not in memory.
                fuser.keep_on_disk(Path(scratch) / "survey")
                check = _survey_check(pipeline, stages, context) if check_on else None
                if check is not None and check.reference_fuser is not None:
                    check.reference_fuser.keep_on_disk(Path(scratch) / "reference")
                lines_started = time.perf_counter()
                _run_lines(executor, stages, fuser, check, writers, summary, work, execution.on_error == "skip")
                summary.phase_seconds["lines"] = time.perf_counter() - lines_started
                with step("survey", f"grid ({fuser.name})") as note:
                    summary.grid = fuser.result()
                    note("no cell with data" if summary.grid is None else
                         f"{summary.grid.shape[1]} x {summary.grid.shape[0]} cells of {summary.grid.resolution_m:g} m")
                if check is not None:
                    checked = time.perf_counter()
                    if check.needs_reference_map():
                        log.info("survey check: the lines again, for the interpolation's map")
                        for part in executor.map(reference_line, stages, survey.lines):
                            check.reference_fuser.merge(part)  # type: ignore[union-attr]
                    summary.grid, summary.survey_check = check.finish(summary.grid)
                    summary.phase_seconds["survey check"] = time.perf_counter() - checked
            if summary.grid is not None:
                summary.grid.notes["SSSBATHY_PINGS"] = json.dumps(ping_counts(summary.lines), sort_keys=True)
            if summary.grid is not None and pipeline.crs is not None and pipeline.crs.is_compound:
                summary.grid.crs = pipeline.crs  # the outputs carry the vertical part too
            written = time.perf_counter()
            with output_set():  # the run's outputs replace the previous ones together, or not at all
                for writer in writers:
                    with step("survey", f"output ({writer.name})") as note:
                        files = writer.finish(summary.grid, summary)
                        note(", ".join(path.name for path in files) or "nothing written")
                    summary.outputs.extend(files)
            summary.phase_seconds["writing"] = time.perf_counter() - written
    except BaseException:
        for writer in writers:
            writer.abort()
        raise
    log.info("run finished in %.1f s", time.perf_counter() - started)
    return summary


def ping_counts(lines: list[dict]) -> dict:
    """What the map is made of, for its tags: pings used, pings dropped (bad fields, corrupt
    navigation, positions off the track), by reason and by line (only the lines that dropped any)."""
    reasons: dict[str, int] = {}
    for line in lines:
        for reason, count in line.get("dropped_reasons", {}).items():
            reasons[reason] = reasons.get(reason, 0) + int(count)
    return {"used": sum(int(line["pings"]) for line in lines),
            "dropped": sum(int(line["dropped_pings"]) for line in lines),
            "dropped_by_reason": reasons,
            "dropped_by_line": {Path(line["file"]).name: int(line["dropped_pings"]) for line in lines if line["dropped_pings"]}}


def _run_lines(executor: Executor, stages: LineStages, fuser: Fuser, check: SurveyCheck | None,
               writers: list[Writer], summary: RunSummary, work: WorkFolder, skip_bad: bool) -> None:
    """Every line of the survey on ``executor``, merged in line order (a line the work folder holds
    a result of, when resuming, is taken from it); progress in pings, moved within a line by the
    estimator when the line runs in this process. Each result is kept in the work folder as it is
    merged, so that a run stopped later resumes after it."""
    lines = stages.survey.lines
    kept = {line.index for line in lines if work.has_result(line.path)}
    if kept:
        log.info("%d of %d lines from the work folder (resumed); %d to run", len(kept), len(lines), len(lines) - len(kept))
    task = run_line_or_failure if skip_bad else run_line
    results: Iterator[LineResult | LineFailure] = executor.map(task, stages, [line for line in lines if line.index not in kept])
    unkept_said = False
    with Meter("lines", stages.survey.pings, unit="ping", parts=len(lines)) as meter:
        for line in lines:
            with meter.part(line.pings):
                if line.index in kept:
                    result = work.load_result(line.path, line, stages.new_fuser)
                else:
                    result = next(results)
                    if isinstance(result, LineFailure):
                        log.warning("%s; the line is skipped (on_error: skip)", result.message)
                        summary.failed_lines.append((result.path, result.message))
                        continue
                    if not work.save_result(line.path, result) and not unkept_said:
                        log.info("the lines' results are not kept for --resume: the fuser or a writer cannot save them")
                        unkept_said = True
            fuser.merge(result.fused)
            if check is not None and result.check is not None:
                check.add_sums(result.check)
            for writer, record in zip(writers, result.records):
                if record is not None:
                    writer.write_line(record)
            summary.lines.append(result.figures)


@contextmanager
def _work_folder(pipeline: Pipeline, execution: Execution) -> Iterator[Path]:
    """The run's work folder: ``execution.work_dir`` (kept), else ``.sssbathy-work/<pipeline name>``
    beside the pipeline, removed when the run succeeds and kept when it stops, for ``--resume``."""
    if execution.work_dir is not None:
        execution.work_dir.mkdir(parents=True, exist_ok=True)
        yield execution.work_dir
        return
    name = pipeline.path.stem if pipeline.path.name not in ("", "-") else "stdin"
    folder = pipeline.base_dir / WORK_FOLDER / name
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:  # a read-only pipeline folder: a temporary one, and no --resume
        folder = Path(tempfile.mkdtemp(prefix="sssbathy-work-"))
        log.info("work folder %s (%s: %s; a stopped run cannot be resumed)", folder, pipeline.base_dir, error.strerror)
        try:
            yield folder
        finally:
            shutil.rmtree(folder, ignore_errors=True)
        return
    yield folder
    shutil.rmtree(folder, ignore_errors=True)
    try:
        folder.parent.rmdir()  # when no other pipeline's work is there
    except OSError:
        pass


def _survey_check(pipeline: Pipeline, stages: LineStages, context: RunContext) -> SurveyCheck:
    """The survey check of the run (the caller knows it runs: a learned estimator, not ``off``).

    The reference map is fused by a second fuser of the pipeline's own type and options, so the
    blend mixes two maps made the same way.
    """
    reference_fuser = stages.new_fuser() if pipeline.survey_check == "blend" else None
    return SurveyCheck(pipeline.survey_check, stages.reference, reference_fuser)


def _aoi_in(pipeline: Pipeline, crs: CRS) -> BaseGeometry | None:
    if pipeline.aoi is None:
        return None
    if pipeline.aoi_crs is None or pipeline.aoi_crs == crs:
        return pipeline.aoi
    transformer = Transformer.from_crs(pipeline.aoi_crs, crs, always_xy=True)
    return shapely.transform(pipeline.aoi, transformer.transform, interleaved=False)
