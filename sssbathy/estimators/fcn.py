"""``estimators.fcn``: the trained network (or an ensemble) as a depth estimator."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np

from sssbathy.errors import ConfigError, SssbathyError
from sssbathy.interpolation import own_altitude
from sssbathy.nn.inputs import recorded_prior, side_inputs, to_metres, window_inputs
from sssbathy.options import StageOptions, option
from sssbathy.products import DepthEstimate, SparseDepth
from sssbathy.progress import advance
from sssbathy.sparse.bottom_track import TrackerSettings, track_bottom
from sssbathy.stages.base import Estimator, RunContext
from sssbathy.swath import Swath
from sssbathy.weights import builtin_members, verify_builtin

if TYPE_CHECKING:
    from sssbathy.nn.checkpoint import LoadedModel

log = logging.getLogger(__name__)

# The first return that blanks the water column of lines without their own altitude: the path
# tracker's, which is rarely early (an early pick keeps water-column pixels; docs/network.md).
WATER_COLUMN_TRACKER = TrackerSettings()


class FcnOptions(StageOptions):
    weights: str = option(
        "builtin",
        description="'builtin' (shipped ensemble), 'builtin-sidescan-only', or checkpoint paths separated by commas",
    )
    overlap: float = option(0.5, description="along-track overlap of inference windows", ge=0, lt=1)
    batch: int = option(8, description="windows per forward pass", unit="windows", ge=1)
    threads: int = option(0, description="CPU threads for torch (0: torch's default)", unit="threads", ge=0)
    no_sparse_weights: str = option(
        "builtin-sidescan-only",
        description="weights for a line with no sparse depth at all (none of its own, none associated) when the main "
        "weights need it; 'none': such a line gets no estimate",
    )
    without_own_nadir: Literal["main", "sidescan-only", "both"] = option(
        "both",
        description="weights for a line that has soundings of other lines associated into it but no nadir depth of its "
        "own, which the main weights never saw in training: 'main', 'sidescan-only' (no_sparse_weights), or 'both' "
        "(default), combined per pixel with weights 1/sigma^2 (mean of the mixture; its variance includes the spread)",
    )


class FcnEstimator(Estimator):
    """Per-pixel depth and uncertainty from the trained FCN (Laplace head), averaged over an ensemble.

    Each side is downsampled to the network's range bins, normalised, tiled along track and
    predicted; depth below the sonar and its standard deviation are brought back to the line's
    samples by linear interpolation across range. Pixels the network places in the water column
    (depth below the sonar not less than the slant range) get no estimate, nor do those in the
    water column: nearer than the ping's altitude, or for a line without a nadir depth of its own,
    than its first seabed return in the waterfall (see :func:`water_column`).
    """

    name = "estimators.fcn"
    learned = True
    Options = FcnOptions
    options: FcnOptions

    def __init__(self, options: FcnOptions, context: RunContext) -> None:
        super().__init__(options, context)
        self._loaded: dict[str, list[LoadedModel]] = {}

    @classmethod
    def check_options(cls, options: FcnOptions, base_dir: Path) -> list[tuple[str, str]]:  # type: ignore[override]
        """Every weights file named exists, is an sssbathy checkpoint, matches its registered sha256
        (shipped weights) and agrees with the other members: checked when the pipeline is validated."""
        problems = []
        for name in ("weights", "no_sparse_weights"):
            spec = getattr(options, name)
            if name == "no_sparse_weights" and spec == "none":
                continue
            try:
                # Shipped weights: their registered sha256 proves them intact, without importing torch.
                verify_builtin(spec) if spec.startswith("builtin") else load_members(spec, base_dir)
            except SssbathyError as error:
                problems.append((name, str(error)))
        return problems

    def members(self, spec: str | None = None) -> list[LoadedModel]:
        """The networks of ``spec`` (default: the ``weights`` option), loaded on first use and checked against their sha256."""
        spec = spec or self.options.weights
        if spec not in self._loaded:
            members = load_members(spec, self.context.base_dir)
            if self.options.threads:
                import torch  # noqa: PLC0415 (torch takes a second to import: only when the network runs)

                torch.set_num_threads(self.options.threads)
            log.info("estimators.fcn: %d member(s) from %s", len(members), spec)
            self._loaded[spec] = members
        return self._loaded[spec]

    def estimate(self, swath: Swath, sparse: SparseDepth) -> DepthEstimate:
        members = self.members()
        fallback = self.options.no_sparse_weights
        plan = choose_weights(zero_sparse=members[0].meta.get("sparse_channel") == "zeroed",
                              has_own_nadir=sparse.has_own_nadir, has_other=sparse.has_any,
                              without_own_nadir=self.options.without_own_nadir, fallback=fallback)
        if plan in ("main", "main, sparse zeroed"):
            return self._estimate_with(members, plan != "main", swath, sparse)
        if plan == "none":
            log.warning("%s: no sparse depth for this line; no estimate (no_sparse_weights: none)", swath.source)
            empty = np.full(swath.port.shape, np.nan, np.float32)
            return DepthEstimate(empty, empty.copy(), empty.copy(), empty.copy())
        # Without a nadir depth of its own the water column ends at the first return either way: find it once.
        water_until = water_column(swath)
        alone = self._estimate_with(self.members(fallback), True, swath, sparse, water_until)
        if plan == "both":
            log.info("%s: no nadir depth of its own; main and %s weights combined", swath.source, fallback)
            return combine_estimates(self._estimate_with(members, False, swath, sparse, water_until), alone)
        log.warning("%s: no %s for this line; estimated with %s", swath.source,
                    "nadir depth of its own" if sparse.has_any else "sparse depth", fallback)
        return alone

    def _estimate_with(self, members: list[LoadedModel], zero_sparse: bool, swath: Swath, sparse: SparseDepth,
                       water_until: np.ndarray | None = None) -> DepthEstimate:
        """Both sides of ``swath`` estimated by ``members`` (with the sparse channel zeroed if ``zero_sparse``);
        ``water_until``: :func:`water_column` of the line, when the caller has it already."""
        bins = int(members[0].meta["bins"])
        window = int(members[0].meta["window_pings"])
        out = {}
        r_native = (np.arange(swath.n_samples) + 0.5) / swath.n_samples
        r_bins = (np.arange(bins) + 0.5) / bins
        if water_until is None:
            water_until = water_column(swath, None if zero_sparse else sparse)
        for side in ("port", "starboard"):
            inputs = side_inputs(swath, None if zero_sparse else sparse, side, bins, recorded_prior(members[0].meta))
            x = window_inputs(inputs.intensity, inputs.sparse_m, inputs.prior_m, inputs.distance_m, swath.slant_range_m)
            from sssbathy.nn.infer import predict_side  # noqa: PLC0415 (imports torch)

            mean, std = predict_side([m.model for m in members], x, window=window, overlap=self.options.overlap,
                                     batch=self.options.batch, on_pings=lambda n: advance(n / 2))  # two sides per ping
            dz = to_metres(mean, swath.slant_range_m)
            sd = to_metres(std, swath.slant_range_m)
            # Back to the line's own samples across range.
            dz_full = np.stack([np.interp(r_native, r_bins, row) for row in dz])
            sd_full = np.stack([np.interp(r_native, r_bins, row) for row in sd])
            r_s = r_native[None, :] * swath.slant_range_m[:, None]
            valid = (dz_full > 0) & (dz_full < r_s)
            # NaN (no altitude, no first return found) compares False: such pings get no estimate.
            valid &= r_s >= water_until[:, None]
            depth = np.where(valid, dz_full + swath.sensor_depth_m[:, None], np.nan)
            out[side] = (depth.astype(np.float32), np.where(valid, sd_full, np.nan).astype(np.float32))
        return DepthEstimate(out["port"][0], out["starboard"][0], out["port"][1], out["starboard"][1])


WeightPlan = Literal["main", "main, sparse zeroed", "fallback", "both", "none"]


def choose_weights(*, zero_sparse: bool, has_own_nadir: bool, has_other: bool, without_own_nadir: str,
                   fallback: str) -> WeightPlan:
    """Which networks estimate a line, from what sparse depth it has and the estimator's options.

    - ``"main, sparse zeroed"``: the main weights with the sparse channel zeroed (weights trained
      that way);
    - ``"main"``: the main weights with the sparse depth: the line has a nadir depth of its own,
      or only other lines' soundings and ``without_own_nadir: main`` (or no fallback weights);
    - ``"none"``: no sparse depth at all and ``no_sparse_weights: none``: no estimate;
    - ``"both"``: other lines' soundings only, ``without_own_nadir: both``: the main weights and the
      fallback (sidescan-only) weights combined per pixel. Networks trained with a sparse prior
      have never seen a window without the line's own nadir depth;
    - ``"fallback"``: the fallback weights alone (no sparse depth, or ``without_own_nadir:
      sidescan-only``); they were trained for windows without any.
    """
    if zero_sparse:
        return "main, sparse zeroed"
    if has_own_nadir:
        return "main"
    if has_other and (without_own_nadir == "main" or fallback == "none"):
        return "main"
    if fallback == "none":
        return "none"
    if has_other and without_own_nadir == "both":
        return "both"
    return "fallback"


def weight_files(spec: str, base_dir: Path) -> list[tuple[Path, str | None]]:
    """The files (and registered sha256, for shipped weights) of a ``weights`` option value.

    ``builtin...`` names shipped weights; anything else is checkpoint paths separated by commas,
    relative ones resolved against ``base_dir`` (the pipeline file's folder, as for every path).
    """
    if spec.startswith("builtin"):
        return [(path, sha) for path, sha in builtin_members(spec)]
    files: list[tuple[Path, str | None]] = []
    for part in spec.split(","):
        if part.strip():
            path = Path(part.strip()).expanduser()
            files.append((path if path.is_absolute() else base_dir / path, None))
    if not files:
        raise ConfigError("estimators.fcn: no weights given")
    return files


def load_members(spec: str, base_dir: Path) -> list[LoadedModel]:
    """The checkpoints of a ``weights`` value, loaded and checked to form one ensemble (same bins and prior)."""
    from sssbathy.nn.checkpoint import load_checkpoint  # noqa: PLC0415 (imports torch)

    members = [load_checkpoint(path, sha) for path, sha in weight_files(spec, base_dir)]
    bins = {m.meta["bins"] for m in members}
    if len(bins) != 1:
        raise ConfigError(f"estimators.fcn: ensemble members disagree on range bins ({sorted(bins)})")
    priors = {recorded_prior(m.meta) for m in members}
    if len(priors) != 1:
        raise ConfigError(f"estimators.fcn: ensemble members were trained with different priors ({', '.join(sorted(priors))})")
    return members


def combine_estimates(a: DepthEstimate, b: DepthEstimate) -> DepthEstimate:
    """Per pixel, the mixture of two estimates with weights 1/sigma^2: its mean, and its standard deviation
    (the weighted variances plus the spread of the means). Where only one has an estimate, that one."""
    sides = []
    for side in ("port", "starboard"):
        d1, d2 = getattr(a, f"{side}_depth_m"), getattr(b, f"{side}_depth_m")
        s1, s2 = getattr(a, f"{side}_sigma_m"), getattr(b, f"{side}_sigma_m")
        w1 = np.where(np.isfinite(d1), 1.0 / np.maximum(s1, 1e-6) ** 2, 0.0)
        w2 = np.where(np.isfinite(d2), 1.0 / np.maximum(s2, 1e-6) ** 2, 0.0)
        total = w1 + w2
        with np.errstate(invalid="ignore", divide="ignore"):
            p1, p2 = w1 / total, w2 / total
            x1, x2 = np.nan_to_num(d1), np.nan_to_num(d2)
            mean = p1 * x1 + p2 * x2
            var = p1 * (np.nan_to_num(s1) ** 2 + x1**2) + p2 * (np.nan_to_num(s2) ** 2 + x2**2) - mean**2
        none = total == 0
        sides.append((np.where(none, np.nan, mean).astype(np.float32),
                      np.where(none, np.nan, np.sqrt(np.maximum(var, 0.0))).astype(np.float32)))
    return DepthEstimate(sides[0][0], sides[1][0], sides[0][1], sides[1][1])


def water_column(swath: Swath, sparse: SparseDepth | None = None) -> np.ndarray:
    """Slant range (m) up to which each ping's samples are water column; NaN where that is not known.

    The network is trained with the water column masked out, so what it outputs there means
    nothing, and it is often shallower than the slant range, so it would pass as seabed and land
    at the nadir far too shallow.

    With ``sparse`` (a line with its own nadir depth) the limit is the ping's altitude, bridged
    over gaps: exact where the seabed is level, and on a slope it only drops the up-slope seabed
    nearer than the altitude. Otherwise (the sidescan-only weights, or a line whose only soundings
    are other lines') it is the first seabed return found in the waterfall by the bottom tracker,
    with :data:`WATER_COLUMN_TRACKER` (the path tracker; a ping without a pick gets no estimate).
    The first return is not fed to the network: it is what any sidescan processor blanks the water
    column by. Why these limits and not others: docs/network.md, "The water column".
    """
    if sparse is not None and sparse.has_own_nadir:
        return own_altitude(swath, sparse)
    track = track_bottom(swath, WATER_COLUMN_TRACKER)
    found = np.count_nonzero(np.isfinite(track.first_return_m))
    if found < swath.n_pings:
        log.warning("%s: no first seabed return found in %d of %d pings; they get no estimate",
                    swath.source, swath.n_pings - found, swath.n_pings)
    return track.first_return_m

