"""``estimators.fcn``: the trained network (or an ensemble) as a depth estimator."""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np
import torch

from sssbathy.errors import ConfigError
from sssbathy.intensity import downsample_bins, downsample_mean_valid, normalize
from sssbathy.nn.checkpoint import LoadedModel, load_checkpoint
from sssbathy.nn.infer import predict_side
from sssbathy.nn.inputs import no_prior, sparse_prior, to_metres, window_inputs
from sssbathy.options import StageOptions, option
from sssbathy.products import DepthEstimate, SparseDepth
from sssbathy.stages.base import Estimator, RunContext
from sssbathy.swath import Swath
from sssbathy.weights import builtin_members

log = logging.getLogger(__name__)


class FcnOptions(StageOptions):
    weights: str = option(
        "builtin",
        description="'builtin' (shipped ensemble), 'builtin-sidescan-only', or checkpoint paths separated by commas",
    )
    overlap: float = option(0.5, description="along-track overlap of inference windows", ge=0, lt=1)
    batch: int = option(8, description="windows per forward pass", unit="windows", ge=1)
    threads: int = option(0, description="CPU threads for torch (0: torch's default)", unit="threads", ge=0)
    use_sparse: bool = option(True, description="feed the associated sparse depth (false: zero it, the no-sparse ablation)")


class FcnEstimator(Estimator):
    """Per-pixel depth and uncertainty from the trained FCN (Laplace head), averaged over an ensemble.

    Each side is downsampled to the network's range bins, normalised, tiled along track and
    predicted; depth below the sonar and its standard deviation are brought back to the line's
    samples by linear interpolation across range. Pixels the network places in the water column
    (depth below the sonar not less than the slant range) get no estimate.
    """

    name = "estimators.fcn"
    Options = FcnOptions
    options: FcnOptions

    def __init__(self, options: FcnOptions, context: RunContext) -> None:
        super().__init__(options, context)
        self._members: list[LoadedModel] | None = None

    def members(self) -> list[LoadedModel]:
        """The loaded networks (loaded on first use, checked against their sha256)."""
        if self._members is None:
            spec = self.options.weights
            if spec.startswith("builtin"):
                files = builtin_members(spec)
            else:
                files = [(Path(p.strip()), None) for p in spec.split(",") if p.strip()]
                if not files:
                    raise ConfigError("estimators.fcn: no weights given")
            self._members = [load_checkpoint(path, sha) for path, sha in files]
            bins = {m.meta["bins"] for m in self._members}
            if len(bins) != 1:
                raise ConfigError(f"estimators.fcn: ensemble members disagree on range bins ({sorted(bins)})")
            if self.options.threads:
                torch.set_num_threads(self.options.threads)
            log.info("estimators.fcn: %d member(s) from %s", len(self._members), spec)
        return self._members

    def estimate(self, swath: Swath, sparse: SparseDepth) -> DepthEstimate:
        members = self.members()
        bins = int(members[0].meta["bins"])
        window = int(members[0].meta["window_pings"])
        zero_sparse = not self.options.use_sparse or members[0].meta.get("sparse_channel") == "zeroed"
        out = {}
        r_native = (np.arange(swath.n_samples) + 0.5) / swath.n_samples
        r_bins = (np.arange(bins) + 0.5) / bins
        for side in ("port", "starboard"):
            intensity = normalize(downsample_bins(getattr(swath, side), bins))
            if zero_sparse:
                sp = np.zeros_like(intensity)
            else:
                sp, _ = downsample_mean_valid(getattr(sparse.image, side), getattr(sparse.image, f"{side}_mask"), bins, 1e-9)
            prior, distance = no_prior(intensity.shape) if zero_sparse else sparse_prior(swath, sparse, side, bins)
            x = window_inputs(intensity, sp, prior, distance, swath.slant_range_m)
            mean, std = predict_side([m.model for m in members], x, window=window, overlap=self.options.overlap,
                                     batch=self.options.batch)
            dz = to_metres(mean, swath.slant_range_m)
            sd = to_metres(std, swath.slant_range_m)
            # Back to the line's own samples across range.
            dz_full = np.stack([np.interp(r_native, r_bins, row) for row in dz])
            sd_full = np.stack([np.interp(r_native, r_bins, row) for row in sd])
            r_s = r_native[None, :] * swath.slant_range_m[:, None]
            valid = (dz_full > 0) & (dz_full < r_s)
            depth = np.where(valid, dz_full + swath.sensor_depth_m[:, None], np.nan)
            out[side] = (depth.astype(np.float32), np.where(valid, sd_full, np.nan).astype(np.float32))
        return DepthEstimate(out["port"][0], out["starboard"][0], out["port"][1], out["starboard"][1])
