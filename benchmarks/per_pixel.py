"""Per-pixel depth error of each estimator on a simulated survey, by slant range (before any fusion).

    python benchmarks/per_pixel.py --survey /tmp/ablation2/D1 [--weights builtin] [--no-fcn]

Runs readers.npz -> sparse.altimeter -> association like the pipeline, then each estimator on
every line, and compares its per-pixel depth with the simulator's per-pixel truth (seabed pixels
only). Tells apart what an estimator gets wrong in the waterfall from what placement and fusion
add (compare with the fused MAE of benchmarks/ablation.py). Prints the MAE and the mean signed error
(estimate - truth, positive: too deep) per band; "sparse interpolation (slant range)" is the
older, not nadir-anchored interpolation.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from sssbathy.association import associate, concat_soundings
from sssbathy.estimators.fcn import FcnEstimator, FcnOptions
from sssbathy.estimators.flat import FlatEstimator, FlatOptions
from sssbathy.estimators.sparse_interp import SparseInterpEstimator, SparseInterpOptions
from sssbathy.formats.npz import load_swath
from sssbathy.products import SparseDepth
from sssbathy.sim.simulate import load_truth
from sssbathy.sparse.altimeter import AltimeterOptions, AltimeterSource
from sssbathy.stages.base import RunContext

BANDS = (0.0, 0.25, 0.5, 0.75, 1.0)  # slant range / the line's range


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--survey", type=Path, required=True, help="a simulated survey folder (lines/, truth/)")
    parser.add_argument("--weights", default="builtin")
    parser.add_argument("--no-fcn", action="store_true", help="only the baselines (fast)")
    args = parser.parse_args()
    context = RunContext(crs=None, resolution_m=0.5)
    lines = sorted((args.survey / "lines").glob("*.npz"))
    if not lines:
        sys.exit(f"{args.survey}: no lines/*.npz")
    swaths = [load_swath(path) for path in lines]
    source = AltimeterSource(AltimeterOptions(), context)
    own = [source.soundings(swath) for swath in swaths]
    survey = concat_soundings(own)
    estimators = {
        "fcn": FcnEstimator(FcnOptions(weights=args.weights), context),
        "sparse interpolation": SparseInterpEstimator(SparseInterpOptions(), context),
        "sparse interpolation (slant range)": SparseInterpEstimator(SparseInterpOptions(nadir_anchored=False), context),
        "flat seabed": FlatEstimator(FlatOptions(), context),
    }
    if args.no_fcn:
        del estimators["fcn"]
    errors: dict[str, list[np.ndarray]] = {name: [] for name in estimators}
    ranges: dict[str, list[np.ndarray]] = {name: [] for name in estimators}
    for swath, mine in zip(swaths, own):
        sparse = SparseDepth(mine, associate(swath, survey))
        truth = load_truth(args.survey / "truth" / swath.source.name)
        fraction = (np.arange(swath.n_samples) + 0.5) / swath.n_samples
        for name, estimator in estimators.items():
            estimate = estimator.estimate(swath, sparse)
            for side, depth in (("port", estimate.port_depth_m), ("starboard", estimate.starboard_depth_m)):
                valid = (truth[f"{side}_code"] == 0) & np.isfinite(depth)
                errors[name].append((depth - truth[f"{side}_depth_m"])[valid])
                ranges[name].append(np.broadcast_to(fraction, depth.shape)[valid])
    header = "| estimator | all pixels | " + " | ".join(f"{lo:.2f}-{hi:.2f} of range" for lo, hi in zip(BANDS[:-1], BANDS[1:])) + " |"
    print(f"{args.survey.name}: per-pixel MAE (mean signed error) in m against the simulated truth, seabed pixels")
    print(header)
    print("|" + " --- |" * (len(BANDS) + 1))
    for name, parts in errors.items():
        err, where = np.concatenate(parts), np.concatenate(ranges[name])
        bands = [err] + [err[(where >= lo) & (where < hi)] for lo, hi in zip(BANDS[:-1], BANDS[1:])]
        cells = [f"{np.abs(e).mean():.3f} ({e.mean():+.3f})" if e.size else "-" for e in bands]
        print(f"| {name} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
