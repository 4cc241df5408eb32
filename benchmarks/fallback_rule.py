"""Which lines should fall back on the sidescan-only weights when part of the sparse depth is missing.

    python -m benchmarks.fallback_rule --work DIR [--weights builtin] [--surveys D1,D2,D3] > docs/results/fallback_rule.md

DIR holds the held-out surveys of ``benchmarks/ablation.py --work DIR`` (D1, D2, D3). Runs the
ablation's 50 % and 30 % rows (where some lines have no nadir depth of their own, only other
lines' soundings) with each value of ``estimators.fcn``'s ``without_own_nadir``: such lines
estimated by the main weights, by the sidescan-only weights, or by both combined per pixel, and
prints the fused MAE of each. A line with no sparse depth at all uses the sidescan-only weights in
every case. ``--surveys`` names other survey folders of the same layouts, e.g. the replicates'
(``D1_911`` ...), to check the choice on seabeds it was not made on.
"""

from __future__ import annotations

import argparse
import copy
import sys
import time
from pathlib import Path

from benchmarks.ablation import row_metrics, runs


ROWS = ("fcn 50%", "fcn 30%")
SURVEYS = ("D1", "D2", "D3")
MODES = ("main", "sidescan-only", "both")  # "both" is the default; --modes runs a subset


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--work", type=Path, required=True, help="the --work folder of benchmarks/ablation.py")
    parser.add_argument("--weights", default="builtin")
    parser.add_argument("--surveys", default=",".join(SURVEYS),
                        help="survey folders in --work, separated by commas (e.g. the replicates' D1_911)")
    parser.add_argument("--modes", default=",".join(MODES), help="values of without_own_nadir to run, separated by commas")
    args = parser.parse_args()
    modes = args.modes.split(",")
    started = time.perf_counter()
    specs = dict(runs(args.weights))
    print("| survey | row | " + " | ".join(f"`{m}`" for m in modes) + " |")
    print("| --- | --- |" + " --- |" * len(modes))
    for key in args.surveys.split(","):
        survey = args.work / key
        if not (survey / "lines").is_dir():
            sys.exit(f"{survey}: no lines/ (run benchmarks/ablation.py or replicates.py --work {args.work} first)")
        out = survey / "runs-fallback"
        out.mkdir(exist_ok=True)
        for row in ROWS:
            cells = []
            for mode in modes:
                spec = copy.deepcopy(specs[row])
                spec["estimator"]["options"]["without_own_nadir"] = mode
                folder = out / mode
                folder.mkdir(exist_ok=True)
                m = row_metrics(survey, row, spec, folder)
                cells.append(f"{m['mae_m']:.3f}")
            print(f"| {key} | {row} | {' | '.join(cells)} |", flush=True)
    print(f"\nMAE (m) of the fused map; done in {(time.perf_counter() - started) / 60:.1f} min")


if __name__ == "__main__":
    main()
