"""What limits the ablation's maps: the pipeline with perfect depths, and the FCN's depths with another sigma.

    python -m benchmarks.oracle --work /tmp/ablation [--weights builtin]

Needs the simulated surveys that `benchmarks/ablation.py --work DIR` keeps (DIR/D1, DIR/D2, ...; every survey folder found there).
Rows, each through the real pipeline (readers.npz -> sparse.altimeter -> placement ->
fusers.weighted -> GeoTIFF) and scored like the ablation:

- "truth per pixel": every pixel gets the simulator's true seabed depth (sigma 0.1 m), so the
  MAE is what navigation errors, placement and gridding alone cost - the floor of any estimator;
- "fcn depth, sparse-interpolation sigma": the FCN's depths, weighted in the fusion by the
  distance-based sigma of estimators.sparse_interp instead of the FCN's own - how much of the
  FCN's error is its depth, and how much the weighting.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import yaml

from sssbathy.estimators.sparse_interp import SparseInterpEstimator, SparseInterpOptions
from sssbathy.evaluate import load_comparison, metrics
from sssbathy.pipeline import load_pipeline, run_pipeline
from sssbathy.products import DepthEstimate, SparseDepth
from sssbathy.sim.simulate import load_truth
from sssbathy.stages.base import Estimator, RunContext
from sssbathy.swath import Swath


class TruthPerPixel(Estimator):
    """Every pixel's true seabed depth from the simulator's per-pixel truth (benchmark only)."""

    name = "benchmark.truth"

    def __init__(self, survey: Path) -> None:
        self.survey = survey

    def estimate(self, swath: Swath, sparse: SparseDepth) -> DepthEstimate:
        truth = load_truth(self.survey / "truth" / swath.source.name)
        sides = []
        for side in ("port", "starboard"):
            depth = truth[f"{side}_depth_m"].astype(np.float32)
            depth[truth[f"{side}_code"] != 0] = np.nan  # only seabed pixels (code 0) have a depth
            sides.append(depth)
        return DepthEstimate(sides[0], sides[1], np.full_like(sides[0], 0.1), np.full_like(sides[1], 0.1))


class OtherSigma(Estimator):
    """Depths of one estimator with the sigma of another."""

    name = "benchmark.other_sigma"

    def __init__(self, depth_from: Estimator, sigma_from: Estimator) -> None:
        self.depth_from, self.sigma_from = depth_from, sigma_from

    def estimate(self, swath: Swath, sparse: SparseDepth) -> DepthEstimate:
        d = self.depth_from.estimate(swath, sparse)
        s = self.sigma_from.estimate(swath, sparse)
        return DepthEstimate(d.port_depth_m, d.starboard_depth_m, s.port_sigma_m, s.starboard_sigma_m)


def run_with(estimator_factory, survey: Path, out: Path, weights: str) -> dict:
    """Run the ablation's pipeline on ``survey`` with the estimator the factory builds; return its metrics."""
    doc = {
        "version": 1, "crs": "auto",
        "reader": {"type": "readers.npz", "options": {"paths": [str(survey / "lines" / "*.npz")]}},
        "sparse_depth": {"type": "sparse.altimeter"},
        "estimator": {"type": "estimators.fcn", "options": {"weights": weights}},
        "fuser": {"type": "fusers.weighted"},
        "grid": {"resolution_m": 0.5},
        "writers": [{"type": "writers.geotiff", "options": {"depth_path": str(out.with_suffix(".tif"))}}],
    }
    path = out.with_suffix(".yaml")
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    pipeline = load_pipeline(path)
    fcn = pipeline.estimator.cls(pipeline.estimator.options, RunContext(crs=None))
    pipeline.estimator.cls = lambda options, context: estimator_factory(fcn)  # type: ignore[assignment]
    run_pipeline(pipeline)
    m = metrics(load_comparison(out.with_suffix(".tif"), survey / "terrain.tif", None))
    return {k: m[k] for k in ("mae_m", "rmse_m", "median_abs_m", "p95_abs_m", "bias_m", "cells")}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--work", type=Path, required=True, help="the --work folder of benchmarks/ablation.py")
    parser.add_argument("--weights", default="builtin")
    parser.add_argument("--out", type=Path, default=Path("docs/results"))
    args = parser.parse_args()
    results: dict[str, dict[str, dict]] = {}
    keys = sorted(folder.name for folder in args.work.iterdir() if (folder / "lines").is_dir() and (folder / "truth").is_dir())
    for key in keys:
        survey = args.work / key
        out = survey / "runs"
        out.mkdir(parents=True, exist_ok=True)
        interp = SparseInterpEstimator(SparseInterpOptions(), RunContext(crs=None))
        rows = {
            "truth per pixel": lambda fcn, s=survey: TruthPerPixel(s),
            "fcn depth, sparse-interpolation sigma": lambda fcn: OtherSigma(fcn, interp),
        }
        results[key] = {}
        for name, factory in rows.items():
            slug = "oracle_" + "".join(ch if ch.isalnum() else "_" for ch in name)
            results[key][name] = run_with(factory, survey, out / slug, args.weights)
            print(f"{key} {name:<40} MAE {results[key][name]['mae_m']:.3f} m", flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "oracle.json").write_text(json.dumps({"weights": args.weights, "results": results}, indent=1))


if __name__ == "__main__":
    main()
