"""The shipped network on surveys made with image-formation families it was never trained on.

The shipped weights were trained on the simulator's original models only (Lambert-type
``cos^n`` scattering, a Gaussian beam, matched gain, gamma speckle), with their parameters
randomised. Every other family of docs/simulator.md ("Families of image formation") is held out
for them. For the same small survey layout and seed, one survey per family value (the others at
their defaults), each run through the product pipeline (``sparse.altimeter``, ``fusers.weighted``,
0.5 m grid) with ``estimators.sparse_interp`` and with ``estimators.fcn`` as it is (``survey_check:
report``) and checked (the default, run again only where the check's weight is below 1).

    python -m benchmarks.families --work DIR [--reuse] [--families scattering_law=mixture;speckle=k_distributed]
        [--out docs/results/families.md]

This is not yet the held-out-family benchmark of #18 (train with one family left out, test on
it): that needs the network retrained on the families.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from benchmarks.ablation import APRON_M, row_metrics, simulated, slug
from benchmarks.survey_check import check_tag
from sssbathy.sim.settings import RANDOM_FAMILIES, resolve_settings
from sssbathy.survey_check import trust_weight

SEED = 921
LAYOUT = {"width_m": 120.0, "height_m": 120.0, "lines": 4, "line_spacing_m": 25.0, "crossing_lines": 1,
          "crossing_spacing_m": 60.0, "line_direction_deg": 90.0, "apron_m": APRON_M}
DEFAULTS = {name: choices[0] for name, choices in RANDOM_FAMILIES.items()}


def cases() -> list[tuple[str, dict[str, str]]]:
    """The defaults, then each other value of each family on its own."""
    out = [("defaults", {})]
    for name, choices in RANDOM_FAMILIES.items():
        out += [(f"{name}={value}", {name: value}) for value in choices[1:]]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--work", type=Path, required=True)
    parser.add_argument("--reuse", action="store_true")
    parser.add_argument("--families", default=None, help="case names separated by ';' (default: all)")
    parser.add_argument("--out", type=Path, default=None, help="write the table here (markdown) and its rows beside it (.json)")
    args = parser.parse_args()
    wanted = args.families.split(";") if args.families else None
    rows = []
    started = time.perf_counter()
    for key, family in cases():
        if wanted is not None and key not in wanted:
            continue
        settings, _ = resolve_settings("gothenburg", {**LAYOUT, **family}, SEED)
        folder, _ = simulated(settings, args.work / slug(key), SEED, args.reuse)
        out = args.work / slug(key) / "runs"
        out.mkdir(parents=True, exist_ok=True)
        t0 = time.perf_counter()
        interp = row_metrics(folder, "interp", {"estimator": {"type": "estimators.sparse_interp"}}, out)
        fcn_spec = {"estimator": {"type": "estimators.fcn"}}
        net = row_metrics(folder, "fcn_report", {**fcn_spec, "survey_check": "report"}, out)
        tag = check_tag(out / "fcn_report.tif")
        weight = trust_weight(tag["ratio"]) if tag.get("checked") else 1.0
        checked = row_metrics(folder, "fcn_blend", {**fcn_spec, "survey_check": "blend"}, out) if weight < 1.0 else net
        row = {"family": key, "interp_mae_m": interp["mae_m"], "fcn_mae_m": net["mae_m"], "checked_mae_m": checked["mae_m"],
               "q": tag.get("ratio"), "weight": weight, "seconds": time.perf_counter() - t0}
        rows.append(row)
        print(json.dumps(row), flush=True)
    minutes = (time.perf_counter() - started) / 60
    text = table(rows, minutes)
    print(text)
    if args.out:
        args.out.write_text(text)
        args.out.with_suffix(".json").write_text(json.dumps(rows, indent=1) + "\n")


def table(rows: list[dict], minutes: float) -> str:
    """The markdown table of the rows."""
    lines = [f"`python -m benchmarks.families --work DIR` ({minutes:.1f} min on this 2-core CPU machine). One survey per "
             f"family value (gothenburg preset, seed {SEED}, 4 lines and a crossing line over 120 x 120 m; the other "
             "families at their defaults). MAE of the fused 0.5 m map against the simulated terrain; q: the survey "
             "check's ratio of the network's to the interpolation's error at hidden soundings; w: the network's weight "
             "in the checked map.", "",
             "| family | interpolation | fcn (as it is) | fcn vs interpolation | fcn, checked (default) | q | w |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        change = 100.0 * (r["fcn_mae_m"] / r["interp_mae_m"] - 1.0)
        q = "-" if r["q"] is None else f"{r['q']:.2f}"
        lines.append(f"| {r['family']} | {r['interp_mae_m']:.3f} | {r['fcn_mae_m']:.3f} | {change:+.0f} % | "
                     f"{r['checked_mae_m']:.3f} | {q} | {r['weight']:.2f} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
