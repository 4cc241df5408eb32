"""The survey check: does a learned estimator fit this survey better than its own soundings interpolated?

A network trained on one family of sonars and seabeds can make a survey of another family worse
than interpolating its soundings, and its sigma does not say so. The survey itself holds the
evidence: where another line's soundings fall in a line's swath, away from its nadir, they are
depths the line's sidescan saw but its own soundings did not. So, for every line that has
soundings of its own:

1. the line is estimated again with another line's soundings hidden (two rounds, see
   :func:`hidden_rounds`), by the estimator and by the reference,
   :class:`~sssbathy.estimators.sparse_interp.SparseInterpEstimator`;
2. both are scored at the hidden pixels farther than :data:`FAR_FACTOR` times the ping's altitude
   (slant range), against the hidden soundings' depths;
3. over the survey, the ratio ``q`` of the estimator's mean absolute error to the reference's sets
   the weight of the estimator's map, :func:`trust_weight`: 1 while ``q <= TRUST_FULL_RATIO``,
   0 from ``q >= TRUST_NONE_RATIO``, linear between;
4. the fused map is ``reference + w (estimator - reference)`` cell by cell, where the reference
   map is the survey fused from the reference estimates with every sounding (the baseline that
   the estimator has to beat), :func:`blend_grids`; it is made, in a pass over the lines after
   the others, only when ``w < 1``.

The rule was fixed before it was measured (docs/network.md, "The survey check"). With fewer than
:data:`MIN_CHECK_PIXELS` hidden pixels (a single line, lines that do not overlap) there is no
evidence: the map is left as the estimator made it and the result says "not checked".
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass, field

import numpy as np
from affine import Affine

from sssbathy.association import associate, concat_soundings
from sssbathy.estimators.sparse_interp import SparseInterpEstimator
from sssbathy.geometry import place, slant_ranges
from sssbathy.interpolation import own_altitude
from sssbathy.products import DepthEstimate, FusedGrid, PlacedPoints, Soundings, SparseDepth, SparseImage
from sssbathy.stages.base import Estimator, Fuser
from sssbathy.swath import Swath

log = logging.getLogger(__name__)

MIN_CHECK_PIXELS = 100
FAR_FACTOR = 1.5
TRUST_FULL_RATIO = 1.0
TRUST_NONE_RATIO = 1.25


def trust_weight(ratio: float) -> float:
    """Weight of the estimator's map for an error ratio ``q`` (estimator MAE / reference MAE at hidden soundings)."""
    if not np.isfinite(ratio):
        return 0.0
    return float(np.clip((TRUST_NONE_RATIO - ratio) / (TRUST_NONE_RATIO - TRUST_FULL_RATIO), 0.0, 1.0))


@dataclass(frozen=True)
class CheckResult:
    """What the survey check measured and decided.

    Attributes:
        mode: ``blend`` (measure and move the map) or ``report`` (measure only).
        pixels: hidden pixels scored (both estimates defined there).
        lines: lines that contributed hidden pixels.
        estimator_mae_m / reference_mae_m: mean absolute error at those pixels, metres (NaN if none).
        sigma_ratio: RMS of the estimator's error over its own sigma there (1 for a calibrated sigma).
    """

    mode: str
    pixels: int
    lines: int
    estimator_mae_m: float
    reference_mae_m: float
    sigma_ratio: float

    @property
    def checked(self) -> bool:
        """Whether there was enough evidence to decide."""
        return self.pixels >= MIN_CHECK_PIXELS

    @property
    def ratio(self) -> float:
        """Estimator MAE over reference MAE at the hidden soundings (NaN when not checked)."""
        if not self.checked or not self.reference_mae_m > 0:
            return float("nan")
        return self.estimator_mae_m / self.reference_mae_m

    @property
    def weight(self) -> float:
        """Weight of the estimator's map in the output (1 when not checked)."""
        return trust_weight(self.ratio) if self.checked else 1.0

    @property
    def applied_weight(self) -> float:
        """The weight the output map was made with: :attr:`weight` in ``blend`` mode, else 1."""
        return self.weight if self.mode == "blend" else 1.0

    def describe(self) -> str:
        """One line for the log and the CLI."""
        if not self.checked:
            return (f"survey check: not checked ({self.pixels} hidden pixels from other lines' soundings, "
                    f"{MIN_CHECK_PIXELS} needed); the estimator's map is used as it is")
        verdict = ("fits this survey" if self.weight == 1.0 else
                   "does not fit this survey" if self.weight == 0.0 else "fits this survey only in part")
        action = (f"map weight {self.applied_weight:.2f}, the rest from estimators.sparse_interp"
                  if self.mode == "blend" and self.weight < 1.0 else f"map weight {self.applied_weight:.2f}")
        return (f"survey check: the estimator {verdict}: MAE {self.estimator_mae_m:.3f} m against "
                f"{self.reference_mae_m:.3f} m for the interpolation at {self.pixels} hidden soundings of "
                f"{self.lines} line(s) (ratio {self.ratio:.2f}); its sigma x{self.sigma_ratio:.2f} of the "
                f"observed error; {action}")

    def tags(self) -> dict[str, str]:
        """Metadata for the rasters (``SSSBATHY_SURVEY_CHECK``)."""
        data = {
            "mode": self.mode, "checked": self.checked, "hidden_pixels": self.pixels, "lines": self.lines,
            "estimator_mae_m": _rounded(self.estimator_mae_m), "reference_mae_m": _rounded(self.reference_mae_m),
            "ratio": _rounded(self.ratio), "sigma_ratio": _rounded(self.sigma_ratio),
            "estimator_weight": round(self.applied_weight, 4), "reference": "estimators.sparse_interp",
        }
        return {"SSSBATHY_SURVEY_CHECK": json.dumps(data, sort_keys=True)}


def _rounded(value: float) -> float | None:
    return round(float(value), 4) if np.isfinite(value) else None


def hidden_rounds(swath: Swath, sparse: SparseDepth, others: list[Soundings]) -> list[tuple[SparseDepth, dict[str, np.ndarray]]]:
    """The line's sparse depth with some other lines' soundings hidden, and the hidden far pixels per side.

    The check asks what a survey with one line's worth of soundings fewer would show, so it
    hides lines, not pixels: hiding single soundings would leave the rest of their track in
    view, and the network reads depth along a track well. Per side, the other line with the
    most far pixels there (usually the neighbouring parallel line) is hidden in the first round,
    every other line (usually the crossing lines) in the second, each round with the rest in
    view. A pixel is hidden when only hidden lines' soundings were associated into it and it
    lies at least :data:`FAR_FACTOR` times the ping's altitude away in slant range (near the
    nadir the line's own soundings already say the depth). No round for a line without a nadir
    depth of its own (it would have nothing to be estimated from).

    ``others`` are the soundings of the survey's other lines, one entry per line; ``sparse`` is
    the line's own soundings and the image of all of them associated, as the estimator had it.
    """
    nadir = own_altitude(swath, sparse)
    if not sparse.has_own_nadir or not others:
        return []
    with np.errstate(invalid="ignore"):
        far = slant_ranges(swath) >= FAR_FACTOR * nadir[:, None]
    images = [associate(swath, line) for line in others]
    sides = ("port", "starboard")
    ranked = {}
    for side in sides:
        counts = [int((getattr(image, f"{side}_mask") & far).sum()) for image in images]
        ranked[side] = [j for j in np.argsort(counts, kind="stable")[::-1] if counts[j] > 0]
    rounds = []
    for hide in (lambda order: order[:1], lambda order: order[1:]):
        hidden_lines = {side: set(hide(ranked[side])) for side in sides}
        if not any(hidden_lines.values()):
            continue
        visible_image = SparseImage.empty(swath)
        masks = {}
        for side in sides:
            shown = [sparse.soundings] + [line for j, line in enumerate(others) if j not in hidden_lines[side]]
            view = associate(swath, concat_soundings(shown))
            setattr(visible_image, side, getattr(view, side))
            setattr(visible_image, f"{side}_mask", getattr(view, f"{side}_mask"))
            visible_image.count += view.count
            masks[side] = far & getattr(sparse.image, f"{side}_mask") & ~getattr(view, f"{side}_mask")
        if any(mask.any() for mask in masks.values()):
            rounds.append((SparseDepth(sparse.soundings, visible_image), masks))
    return rounds


@dataclass
class LineCheckSums:
    """What the check found on one line, or on several added together: hidden pixels, lines with
    any, and the sums of absolute errors (estimator, interpolation) and of squared error over sigma."""

    pixels: int = 0
    lines: int = 0
    abs_estimator: float = 0.0
    abs_reference: float = 0.0
    squared_z: float = 0.0

    def add(self, other: LineCheckSums) -> None:
        """Add another line's sums (lines are added in line order, so totals do not depend on who computed them)."""
        self.pixels += other.pixels
        self.lines += other.lines
        self.abs_estimator += other.abs_estimator
        self.abs_reference += other.abs_reference
        self.squared_z += other.squared_z


def check_line(swath: Swath, sparse: SparseDepth, estimator: Estimator, reference: SparseInterpEstimator,
               others: list[Soundings]) -> LineCheckSums:
    """Check one line (already estimated with all soundings by the caller): its hidden rounds
    estimated by ``estimator`` and ``reference``, scored at the hidden pixels.

    ``others``: the soundings of every other line of the survey, one entry per line.
    """
    rounds = hidden_rounds(swath, sparse, others)
    if not rounds:
        log.info("%s: survey check: no other line's soundings far in its swath, or no nadir depth of its own",
                 swath.source)
        return LineCheckSums()
    parts = [_errors(swath, sparse, masks, estimator.estimate(swath, view), reference, view) for view, masks in rounds]
    est_err, ref_err, z = (np.concatenate(values) for values in zip(*parts))
    if est_err.size == 0:
        return LineCheckSums()
    log.info("%s: survey check: %d hidden pixels in %d round(s), MAE %.3f m (estimator) against %.3f m (interpolation)",
             swath.source, est_err.size, len(rounds), np.abs(est_err).mean(), np.abs(ref_err).mean())
    return LineCheckSums(int(est_err.size), 1, float(np.abs(est_err).sum()), float(np.abs(ref_err).sum()),
                         float((z**2).sum()))


@dataclass
class SurveyCheck:
    """Collects the check line by line during a run and applies it to the fused grid at the end.

    ``reference`` scores the hidden pixels for the check; in ``blend`` mode, when the weight is
    below 1, ``reference_fuser`` holds the interpolation's map of the survey, which the caller
    fuses (see :meth:`needs_reference_map`) before :meth:`finish`.
    """

    mode: str
    reference: SparseInterpEstimator
    reference_fuser: Fuser | None
    _sums: LineCheckSums = field(default_factory=LineCheckSums)

    def add_sums(self, sums: LineCheckSums) -> None:
        """Add one line's sums, checked wherever the line was processed."""
        self._sums.add(sums)

    def result(self) -> CheckResult:
        """The survey-wide figures and decision so far."""
        s = self._sums
        n = max(s.pixels, 1)
        nan = float("nan")
        return CheckResult(
            mode=self.mode, pixels=s.pixels, lines=s.lines,
            estimator_mae_m=s.abs_estimator / n if s.pixels else nan,
            reference_mae_m=s.abs_reference / n if s.pixels else nan,
            sigma_ratio=float(np.sqrt(s.squared_z / n)) if s.pixels else nan,
        )

    def needs_reference_map(self) -> bool:
        """Whether the map is to be blended, so the caller must fuse the interpolation's map of
        every line (:func:`reference_points`) into ``reference_fuser`` before :meth:`finish`; a
        survey the network fits pays nothing for it."""
        return self.reference_fuser is not None and self.result().applied_weight < 1.0

    def finish(self, grid: FusedGrid | None) -> tuple[FusedGrid | None, CheckResult]:
        """The output grid (blended in ``blend`` mode) carrying the check in its notes, and the result."""
        result = self.result()
        log.log(logging.WARNING if result.checked and result.weight < 1.0 else logging.INFO, "%s", result.describe())
        if self.needs_reference_map():
            grid = blend_grids(grid, self.reference_fuser.result(), result.applied_weight)  # type: ignore[union-attr]
        if grid is not None:
            grid.notes.update(result.tags())
        return grid, result


def reference_points(swath: Swath, sparse: SparseDepth, reference: SparseInterpEstimator) -> PlacedPoints | None:
    """One line estimated by the interpolation with all its soundings and placed, for the reference
    map (None for a line without any sparse depth: the interpolation has nothing to give it)."""
    if not sparse.has_any:
        return None
    return place(swath, reference.estimate(swath, sparse))


def _errors(swath: Swath, sparse: SparseDepth, masks: dict[str, np.ndarray], estimate: DepthEstimate,
            reference: SparseInterpEstimator, view: SparseDepth) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Errors of the estimate and of the reference (from ``view``, at those pixels only) at the hidden
    pixels where both have a depth, and the estimator's error over its sigma."""
    est_err, ref_err, z = [], [], []
    for side, mask in masks.items():
        k, i = np.nonzero(mask)
        truth = getattr(sparse.image, side)[k, i].astype(np.float64) + swath.sensor_depth_m[k]
        d_est = getattr(estimate, f"{side}_depth_m")[k, i].astype(np.float64)
        s_est = getattr(estimate, f"{side}_sigma_m")[k, i].astype(np.float64)
        d_ref = reference.depth_at(swath, view, side, k, i)
        both = np.isfinite(d_est) & np.isfinite(d_ref)
        est_err.append(d_est[both] - truth[both])
        ref_err.append(d_ref[both] - truth[both])
        z.append(est_err[-1] / np.maximum(np.nan_to_num(s_est[both], nan=np.inf), 1e-6))
    return np.concatenate(est_err), np.concatenate(ref_err), np.concatenate(z)


def blend_grids(estimated: FusedGrid | None, reference: FusedGrid | None, weight: float) -> FusedGrid | None:
    """``reference + weight (estimated - reference)`` per cell, on the union of both grids.

    Both grids are on the same lattice (cells anchored to multiples of the resolution). A cell
    only one grid has keeps that grid's depth, unless that grid's weight is 0. The uncertainty
    blends the same way, ``sigma = (1 - w) sigma_ref + w sigma_est`` (the bound for fully
    correlated errors), and the confidence is ``1 / sigma^2``. ``depth_shift_m`` holds, per cell
    of the union, how far the output moved from the estimator's depth (NaN where the estimator's
    cell was dropped), so point clouds can follow the grid.
    """
    if weight >= 1.0 or reference is None:
        return estimated
    if estimated is None:
        return reference
    res = estimated.resolution_m
    west = min(estimated.transform.c, reference.transform.c)
    north = max(estimated.transform.f, reference.transform.f)
    east = max(g.transform.c + g.shape[1] * res for g in (estimated, reference))
    south = min(g.transform.f - g.shape[0] * res for g in (estimated, reference))
    shape = (int(round((north - south) / res)), int(round((east - west) / res)))

    def pasted(grid: FusedGrid) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        row = int(round((north - grid.transform.f) / res))
        col = int(round((grid.transform.c - west) / res))
        box = (slice(row, row + grid.shape[0]), slice(col, col + grid.shape[1]))
        depth, sigma, count = np.full(shape, np.nan), np.full(shape, np.nan), np.zeros(shape)
        has = (grid.count > 0) & np.isfinite(grid.depth_m)
        depth[box] = np.where(has, grid.depth_m, np.nan)
        sigma[box] = np.where(has, grid.uncertainty_m, np.nan)
        count[box] = np.where(has, grid.count, 0)
        return depth, sigma, count

    d_e, s_e, n_e = pasted(estimated)
    d_r, s_r, n_r = pasted(reference)
    has_e, has_r = np.isfinite(d_e), np.isfinite(d_r)
    both = has_e & has_r
    w = float(weight)
    depth = np.where(both, d_r + w * (d_e - d_r), np.where(has_r, d_r, d_e if w > 0 else np.nan))
    sigma = np.where(both, (1 - w) * s_r + w * s_e, np.where(has_r, s_r, s_e if w > 0 else np.nan))
    count = np.where(has_e & (w > 0), n_e, np.where(has_r, n_r, 0))
    with np.errstate(divide="ignore"):
        confidence = np.where(np.isfinite(sigma), 1.0 / np.maximum(sigma, 1e-6) ** 2, np.nan)
    shift = np.where(has_e & np.isfinite(depth), depth - d_e, np.nan)
    return FusedGrid(
        depth_m=depth.astype(np.float32),
        confidence=confidence.astype(np.float32),
        count=count.astype(np.float32),
        transform=Affine(res, 0.0, west, 0.0, -res, north),
        crs=estimated.crs,
        resolution_m=res,
        notes=dict(estimated.notes),
        depth_shift_m=shift.astype(np.float32),
    )
