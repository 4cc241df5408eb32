"""The ablation's three held-out surveys redrawn with other seeds: is the network's lead over the baselines more than one seabed's luck?

    python -m benchmarks.replicates --work /tmp/replicates [--offsets 10,20] [--weights builtin] [--reuse] [--rows 'A;B']

For each of D1, D2, D3 of benchmarks/ablation.py (same preset, settings and line layout) and each
seed offset, simulates the survey with seed + offset (seeds that no training survey uses), runs
the FCN and the baselines through the same pipeline and fusion, and prints the fused MAE, the
best baseline and the FCN's lead over it, then the mean over all draws of each survey. ``--rows``
runs other rows of the ablation instead (names separated by ';'); the lead is printed only when
"fcn 100%" and a baseline are among them.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from benchmarks.ablation import SURVEYS, run_row, runs, simulated

from sssbathy.evaluate import load_comparison, metrics
from sssbathy.sim.settings import resolve_settings

ROWS = ("fcn 100%", "sparse interpolation", "sparse interpolation (slant range)", "flat seabed")
BASELINES = ROWS[1:]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--work", type=Path, required=True, help="where the surveys and rasters go")
    parser.add_argument("--offsets", default="10,20", help="seed offsets, separated by commas")
    parser.add_argument("--weights", default="builtin")
    parser.add_argument("--reuse", action="store_true", help="use surveys already in --work whose seed and settings match")
    parser.add_argument("--rows", default=";".join(ROWS), help="ablation rows to run, separated by ';'")
    args = parser.parse_args()
    rows = [r for r in args.rows.split(";") if r]
    baselines = [r for r in rows if r in BASELINES]
    with_lead = "fcn 100%" in rows and bool(baselines)
    offsets = [int(v) for v in args.offsets.split(",") if v.strip()]
    specs = dict(runs(args.weights))
    unknown = [r for r in rows if r not in specs]
    if unknown:
        sys.exit(f"unknown rows: {', '.join(unknown)} (see benchmarks/ablation.py)")
    started = time.perf_counter()
    print("| survey | seed | " + " | ".join(rows) + (" | best baseline | FCN lead |" if with_lead else " |"))
    print("|" + " --- |" * (len(rows) + (4 if with_lead else 2)))
    leads: dict[str, list[float]] = {}
    for key, (preset, seed, overrides) in SURVEYS.items():
        for offset in offsets:
            settings, _ = resolve_settings(preset, overrides, seed + offset)
            folder, terrain = simulated(settings, args.work / f"{key}_{seed + offset}", seed + offset, args.reuse)
            out = folder / "runs"
            out.mkdir(exist_ok=True)
            mae = {name: metrics(load_comparison(run_row(folder, name, specs[name], out), terrain))["mae_m"] for name in rows}
            cells = f"| {key} | {seed + offset} | " + " | ".join(f"{mae[n]:.3f}" for n in rows)
            if not with_lead:
                print(cells + " |", flush=True)
                continue
            best = min(baselines, key=mae.get)
            lead = 1.0 - mae["fcn 100%"] / mae[best]
            leads.setdefault(key, []).append(lead)
            print(cells + f" | {best} | {lead:+.0%} |", flush=True)
    print()
    for key, values in leads.items():
        print(f"- {key}: FCN lead over the best baseline {', '.join(f'{v:+.0%}' for v in values)} (mean {sum(values) / len(values):+.0%})")
    print(f"\ndone in {(time.perf_counter() - started) / 60:.1f} min")


if __name__ == "__main__":
    main()
