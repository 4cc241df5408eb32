"""Per-pixel depth error of each estimator on a simulated survey, by slant range or by distance to the nearest sounding (before any fusion).

    python -m benchmarks.per_pixel --survey /tmp/ablation2/D1 [--weights builtin] [--no-fcn] [--by distance]

Runs readers.npz -> sparse.altimeter -> association like the pipeline, then each estimator on
every line, and compares its per-pixel depth with the simulator's per-pixel truth (seabed pixels
only). Tells apart what an estimator gets wrong in the waterfall from what placement and fusion
add (compare with the fused MAE of benchmarks/ablation.py). Prints the MAE and the mean signed error
(estimate - truth, positive: too deep) per band; "sparse interpolation (slant range)" is the
older, not nadir-anchored interpolation. ``--by distance`` bands the pixels by their distance to the
nearest known sparse depth (m, in the plane the sparse interpolation works in: along track x range
beyond the first return), which is what the fusion's weights mostly follow.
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
from sssbathy.interpolation import sparse_surface
from sssbathy.formats.npz import load_swath
from sssbathy.geometry import slant_ranges
from sssbathy.products import SparseDepth
from sssbathy.sim.simulate import load_truth
from sssbathy.sparse.altimeter import AltimeterOptions, AltimeterSource
from sssbathy.stages.base import RunContext

BANDS = {
    "range": ((0.0, 0.25, 0.5, 0.75, 1.0), "of range"),  # slant range / the line's range
    "distance": ((0.0, 2.0, 5.0, 10.0, 20.0, np.inf), "m from a sounding"),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--survey", type=Path, required=True, help="a simulated survey folder (lines/, truth/)")
    parser.add_argument("--weights", default="builtin")
    parser.add_argument("--no-fcn", action="store_true", help="only the baselines (fast)")
    parser.add_argument("--by", choices=sorted(BANDS), default="range", help="what the bands are of")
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
        if args.by == "range":
            where_side = {side: np.broadcast_to((np.arange(swath.n_samples) + 0.5) / swath.n_samples, swath.port.shape)
                          for side in ("port", "starboard")}
        else:
            r_s = slant_ranges(swath)
            where_side = {side: sparse_surface(swath, sparse, side, r_s)[1] for side in ("port", "starboard")}
        for name, estimator in estimators.items():
            estimate = estimator.estimate(swath, sparse)
            for side, depth in (("port", estimate.port_depth_m), ("starboard", estimate.starboard_depth_m)):
                valid = (truth[f"{side}_code"] == 0) & np.isfinite(depth)
                errors[name].append((depth - truth[f"{side}_depth_m"])[valid])
                ranges[name].append(where_side[side][valid])
    edges, unit = BANDS[args.by]
    header = "| estimator | all pixels | " + " | ".join(f"{lo:g}-{hi:g} {unit}" for lo, hi in zip(edges[:-1], edges[1:])) + " |"
    print(f"{args.survey.name}: per-pixel MAE (mean signed error) in m against the simulated truth, seabed pixels")
    print(header)
    print("|" + " --- |" * (len(edges) + 1))
    for name, parts in errors.items():
        err, where = np.concatenate(parts), np.concatenate(ranges[name])
        bands = [err] + [err[(where >= lo) & (where < hi)] for lo, hi in zip(edges[:-1], edges[1:])]
        cells = [f"{np.abs(e).mean():.3f} ({e.mean():+.3f})" if e.size else "-" for e in bands]
        print(f"| {name} | " + " | ".join(cells) + " |")
    # Every estimator covers nearly the same pixels; the shares are those of the first one's.
    first = np.concatenate(next(iter(ranges.values())))
    shares = [1.0] + [float(np.mean((first >= lo) & (first < hi))) for lo, hi in zip(edges[:-1], edges[1:])]
    print(f"| share of pixels ({next(iter(ranges))}) | " + " | ".join(f"{share:.0%}" for share in shares) + " |")


if __name__ == "__main__":
    main()
