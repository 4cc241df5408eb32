"""Fused-map MAE of the ablation's sparse-depth rows for several sets of weights, side by side.

    python -m benchmarks.compare_maps --work DIR WEIGHTS [WEIGHTS ...] [--modes main,both] [--surveys D1,D2,D3]

DIR holds the held-out surveys of ``benchmarks/ablation.py --work DIR``. WEIGHTS is anything
``estimators.fcn``'s ``weights`` takes (``builtin``, or checkpoint paths separated by commas).
Runs the rows "fcn 100%", "fcn 50%" and "fcn 30%" through the real pipeline with each set of
weights and, for the 50 % and 30 % rows, each ``without_own_nadir`` in ``--modes``, and prints
one table: a row per (survey, row, mode), a column per set of weights. For judging a candidate
set of weights on the held-out maps before it is shipped.
"""

from __future__ import annotations

import argparse
import copy
import sys
import time
from pathlib import Path

from benchmarks.ablation import row_metrics, runs, slug


ROWS = ("fcn 100%", "fcn 50%", "fcn 30%")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--work", type=Path, required=True, help="the --work folder of benchmarks/ablation.py")
    parser.add_argument("weights", nargs="+", help="sets of weights to compare")
    parser.add_argument("--modes", default="main,both", help="without_own_nadir values for the 50 %% and 30 %% rows")
    parser.add_argument("--surveys", default="D1,D2,D3")
    args = parser.parse_args()
    started = time.perf_counter()
    modes = args.modes.split(",")
    print("| survey | row | without_own_nadir | " + " | ".join(f"`{w}`" for w in args.weights) + " |")
    print("| --- | --- | --- |" + " --- |" * len(args.weights))
    for key in args.surveys.split(","):
        survey = args.work / key
        if not (survey / "lines").is_dir():
            sys.exit(f"{survey}: no lines/ (run benchmarks/ablation.py --work {args.work} first)")
        for row in ROWS:
            for mode in (["-"] if row == "fcn 100%" else modes):
                cells = []
                for n, weights in enumerate(args.weights):
                    spec = copy.deepcopy(dict(runs(weights))[row])
                    if mode != "-":
                        spec["estimator"]["options"]["without_own_nadir"] = mode
                    out = survey / "runs-compare" / f"{n}_{slug(mode)}"
                    out.mkdir(parents=True, exist_ok=True)
                    m = row_metrics(survey, row, spec, out)
                    cells.append(f"{m['mae_m']:.3f}")
                print(f"| {key} | {row} | {mode} | " + " | ".join(cells) + " |", flush=True)
    print(f"\nMAE (m) of the fused map; done in {(time.perf_counter() - started) / 60:.1f} min")


if __name__ == "__main__":
    main()
