"""The line phase: one survey line through association, estimate, placement and its own fuser.

A line is a task that any process can run: :func:`run_line` takes the frozen
:class:`~sssbathy.pipeline.survey.Survey`'s line and a :class:`LineStages` (picklable: stage
classes and options, the survey's soundings; the stages themselves are built once per process),
and returns a :class:`LineResult` holding the line's own fuser, its survey-check sums and what
each writer needs of it. The caller merges the results in line order (:mod:`sssbathy.pipeline.runner`),
which is what makes every executor give the same grid to the last bit.
"""

from __future__ import annotations

import logging
import os
import socket
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sssbathy.association import associate
from sssbathy.errors import DataError
from sssbathy.estimators.sparse_interp import SparseInterpEstimator
from sssbathy.footprint import line_footprint
from sssbathy.geometry import place
from sssbathy.memory import peak_resident_mb
from sssbathy.options import StageOptions
from sssbathy.pipeline.steps import step
from sssbathy.pipeline.survey import Survey, SurveyLine
from sssbathy.products import LineProduct, Soundings, SparseDepth
from sssbathy.stages.base import Estimator, Fuser, RunContext, Stage, Writer
from sssbathy.survey_check import LineCheckSums, check_line, reference_points
from sssbathy.swath import Swath

log = logging.getLogger(__name__)


@dataclass
class LineStages:
    """What a process needs to run the survey's lines: picklable, sent once to each worker.

    Attributes:
        context: the run's context (output CRS and AOI resolved).
        survey: the frozen survey.
        estimator, fuser: ``(class, options)`` of the pipeline's estimator and fuser.
        writers: ``(class, options)`` of each writer, for :meth:`Writer.line_record`; None for a
            writer that takes no lines.
        check: whether the survey check runs (a learned estimator, ``survey_check`` not ``off``).
    """

    context: RunContext
    survey: Survey
    estimator: tuple[type[Stage], StageOptions]
    fuser: tuple[type[Stage], StageOptions]
    writers: list[tuple[type[Stage], StageOptions] | None]
    check: bool
    _built: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["_built"] = {}  # stages are built where they run (the network loaded once per process)
        return state

    def _stage(self, key: str, spec: tuple[type[Stage], StageOptions]) -> Any:
        if key not in self._built:
            cls, options = spec
            self._built[key] = cls(options, self.context)
        return self._built[key]

    @property
    def built_estimator(self) -> Estimator:
        """The estimator, built once in this process."""
        return self._stage("estimator", self.estimator)

    @property
    def reference(self) -> SparseInterpEstimator:
        """The survey check's interpolation, built once in this process."""
        return self._stage("reference", (SparseInterpEstimator, SparseInterpEstimator.Options()))

    def new_fuser(self) -> Fuser:
        """An empty fuser of the pipeline's type and options (one per line; merged in line order)."""
        cls, options = self.fuser
        return cls(options, self.context, self.survey.grid)  # type: ignore[call-arg, return-value]

    def writer(self, position: int) -> Writer | None:
        """The writer at ``position``, built once in this process (only for its line records)."""
        spec = self.writers[position]
        return None if spec is None else self._stage(f"writer {position}", spec)


@dataclass
class LineResult:
    """What one line gives the survey: its fuser, its check sums, each writer's record, its figures."""

    index: int
    fused: Fuser
    check: LineCheckSums | None
    records: list[LineProduct | None]
    figures: dict[str, Any]


@dataclass
class LineFailure:
    """A line whose data was bad (``on_error: skip``): which, and the error's one line."""

    index: int
    path: Path
    message: str


def run_line_or_failure(stages: LineStages, line: SurveyLine) -> LineResult | LineFailure:
    """:func:`run_line`, with a data error turned into a :class:`LineFailure` (``on_error: skip``)."""
    try:
        return run_line(stages, line)
    except DataError as error:
        return LineFailure(line.index, line.path, str(error))


def run_line(stages: LineStages, line: SurveyLine) -> LineResult:
    """Estimate, place and fuse one line of the survey (and check it, when the check runs)."""
    started = time.perf_counter()
    swath = line.load()
    estimator = stages.built_estimator
    product = process_line(line.index, swath, line.soundings, stages.survey.soundings, estimator)
    fused = stages.new_fuser()
    with step(swath, f"fusion ({fused.name})"):
        fused.add(product.points)
    sums = None
    if stages.check:
        with step(swath, "survey check"):
            sums = check_line(swath, SparseDepth(product.soundings, product.sparse_image), estimator,
                              stages.reference, stages.survey.others(line))
    records = []
    for position in range(len(stages.writers)):
        writer = stages.writer(position)
        records.append(None if writer is None else writer.line_record(product))
    figures = {
        "file": str(line.path),
        "pings": swath.n_pings,
        "dropped_pings": line.dropped_pings,
        "dropped_reasons": line.dropped_reasons,
        "soundings": product.soundings.count,
        "associated": product.sparse_image.count,
        "points": product.points.count,
        "footprint_m2": float(product.footprint.area),
        "duration_s": swath.duration_s,
        "worker": f"{socket.gethostname()}:{os.getpid()}",
        "worker_peak_mb": round(peak_resident_mb(), 1),  # the process that ran the line, so far
        "seconds": round(time.perf_counter() - started, 3),
    }
    log.info("%s: %d pings, %d own soundings, %d associated, %d points placed", line.path, swath.n_pings,
             product.soundings.count, product.sparse_image.count, product.points.count)
    return LineResult(line.index, fused, sums, records, figures)


def reference_line(stages: LineStages, line: SurveyLine) -> Fuser:
    """One line of the survey check's reference map: the interpolation with all its soundings, fused."""
    swath = line.load()
    fused = stages.new_fuser()
    points = reference_points(swath, SparseDepth(line.soundings, associate(swath, stages.survey.soundings)),
                              stages.reference)
    if points is not None:
        fused.add(points)
    return fused


def process_line(index: int, swath: Swath, soundings: Soundings, survey_soundings: Soundings, estimator: Estimator) -> LineProduct:
    """Associated sparse image, per-pixel estimate, placed points and footprint of one line (output CRS).

    Each step is logged (INFO, ``sssbathy run -v``) with what it made and how long it took.
    """
    with step(swath, "association") as note:
        image = associate(swath, survey_soundings)
        note(f"{image.count} of the survey's {survey_soundings.count} soundings into its waterfall")
    with step(swath, f"estimate ({estimator.name})") as note:
        estimate = estimator.estimate(swath, SparseDepth(soundings, image))
        estimated = int(np.isfinite(estimate.port_depth_m).sum() + np.isfinite(estimate.starboard_depth_m).sum())
        note(f"{estimated} of {2 * swath.port.size} pixels")
    with step(swath, "placement") as note:
        points = place(swath, estimate)
        footprint = line_footprint(swath, estimate)
        note(f"{points.count} points, footprint {footprint.area:.0f} m^2")
    return LineProduct(index, swath, soundings, image, estimate, points, footprint)


def takes_lines(writer_cls: type[Stage]) -> bool:
    """Whether a writer class does anything with lines (overrides :meth:`Writer.write_line`)."""
    return getattr(writer_cls, "write_line", None) is not Writer.write_line
