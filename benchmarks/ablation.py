"""The paper's ablation tables on held-out simulated surveys: sparse-depth quantity, fusion, baselines, resolution.

    python -m benchmarks.ablation [--out docs/results] [--weights builtin] [--work DIR [--reuse]] [--rows 'a;b' [--merge]]

Simulates two held-out surveys (seeds never used for training):
- D1, "gothenburg"-like (9-25 m, hills, boulders), lines east-west: orthogonal to the
  north-south lines of the training surveys, as in the paper's Dataset 1;
- D2, "flat-lake"-like (10-14 m), lines north-south, as the paper's Dataset 2;
- D3, "gothenburg"-like, seed 903: 4 lines at 45 deg crossed by 4 at 135 deg (orthogonal lines,
  both directions unseen in training); only the rows in CORE_ROWS.
Runs every combination through the real pipeline (readers.npz -> sparse.altimeter ->
estimator -> fuser -> writers.geotiff), evaluates each depth raster against the simulated
terrain with `sssbathy.evaluate`, and writes results.json, results.md (the tables) and the
four-panel figures into --out.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import yaml

from sssbathy.evaluate import load_comparison, metrics
from sssbathy.pipeline import load_pipeline, run_pipeline
from sssbathy.plots import plot_evaluation
from sssbathy.sim.settings import SimSettings, resolve_settings
from sssbathy.sim.simulate import simulate_survey

PAPER = {  # Xie, Bore, Folkesson, IEEE JOE: MAE (m) on their Dataset 1 / Dataset 2
    "fcn 100%": (0.059, 0.043), "fcn 50%": (0.074, 0.053), "fcn 30%": (0.082, 0.060), "fcn 0% (sidescan only)": (0.734, 0.200),
    "fcn 100%, plain mean": (0.071, None),
}

# Seabed beyond the 200 x 200 m surveyed area, as far as the 50 m range reaches: without it the
# outer lines' far range sees the simulated seabed end, which no real survey does, and the cells
# within 15 m of that edge (a fifth of the map) had 1.8 to 3.5 times the error of those 30 m or more inside
# (docs/lab.md, "The edge of the simulated terrain").
APRON_M = 50.0
SURVEYS = {
    "D1": ("gothenburg", 901, {"width_m": 200.0, "height_m": 200.0, "lines": 6, "line_spacing_m": 25.0,
                               "crossing_lines": 0, "line_direction_deg": 90.0, "apron_m": APRON_M}),
    "D2": ("flat-lake", 902, {"width_m": 200.0, "height_m": 200.0, "lines": 6, "line_spacing_m": 25.0,
                              "crossing_lines": 0, "line_direction_deg": 0.0, "apron_m": APRON_M}),
    # The acceptance survey read literally: orthogonal (crossing) lines, both directions unseen in training.
    "D3": ("gothenburg", 903, {"width_m": 200.0, "height_m": 200.0, "lines": 4, "line_spacing_m": 25.0,
                               "crossing_lines": 4, "crossing_spacing_m": 25.0, "line_direction_deg": 45.0,
                               "apron_m": APRON_M}),
}
# D3 runs the rows its acceptance needs only (its lines are longer, the run time counts).
CORE_ONLY = {"D3"}
CORE_ROWS = {"fcn 100%", "fcn 50%", "fcn 30%", "fcn 0% (sidescan only)", "fcn 100%, plain mean", "sparse interpolation",
             "fcn, bottom-tracked nadir (no altimeter)", "fcn, bottom-tracked nadir (tracker: ping)",
             "fcn 30%, bottom track on the other lines",
             "sparse interpolation (slant range)", "flat seabed", "shape from shading"}


def runs(weights: str) -> list[tuple[str, dict]]:
    """(row name, pipeline overrides) of every combination."""
    fcn = {"type": "estimators.fcn", "options": {"weights": weights}}
    return [
        ("fcn 100%", {"estimator": fcn}),
        ("fcn 50%", {"estimator": fcn, "sparse_fraction": 0.5}),
        ("fcn 30%", {"estimator": fcn, "sparse_fraction": 0.3}),
        ("fcn 0% (sidescan only)", {"estimator": {"type": "estimators.fcn", "options": {"weights": f"{weights}-sidescan-only"}},
                                    "sparse": "sparse.none"}),
        # No altimeter at all: every line's nadir depth from sparse.nadir's bottom track (default path tracker).
        ("fcn, bottom-tracked nadir (no altimeter)", {"estimator": fcn, "sparse": "sparse.nadir"}),
        ("fcn, bottom-tracked nadir (tracker: ping)", {"estimator": fcn, "sparse": "sparse.nadir",
                                                       "sparse_options": {"tracker": "ping"}}),
        # The 30 % row's lines without altimeter bottom-tracked instead of left without a nadir depth.
        ("fcn 30%, bottom track on the other lines", {"estimator": fcn, "sparse_fraction": 0.3,
                                                      "sparse_options": {"without_altimeter": "bottom-track"}}),
        ("fcn 100%, plain mean", {"estimator": fcn, "fuser": {"type": "fusers.mean"}}),
        ("fcn 100%, thresholded (sigma <= 0.9 m)", {"estimator": fcn, "fuser": {"type": "fusers.threshold", "options": {"max_sigma_m": 0.9}}}),
        ("fcn 100%, 0.25 m grid", {"estimator": fcn, "resolution": 0.25}),
        ("sparse interpolation", {"estimator": {"type": "estimators.sparse_interp"}}),
        ("sparse interpolation (slant range)", {"estimator": {"type": "estimators.sparse_interp", "options": {"nadir_anchored": False}}}),
        ("flat seabed", {"estimator": {"type": "estimators.flat"}}),
        ("shape from shading", {"estimator": {"type": "estimators.shading"}}),
        ("sparse interpolation, 0.25 m grid", {"estimator": {"type": "estimators.sparse_interp"}, "resolution": 0.25}),
    ]


def slug(name: str) -> str:
    """The file name (without suffix) a row's pipeline and rasters get."""
    return "".join(ch if ch.isalnum() else "_" for ch in name)


def pipeline_for(survey: Path, name: str, spec: dict, out: Path) -> Path:
    stem = slug(name)
    sparse_type = spec.get("sparse", "sparse.altimeter")
    options = spec.get("sparse_options", {})
    sparse = {"type": sparse_type, "options": options} if options else {"type": sparse_type}
    if "sparse_fraction" in spec:  # the lines left out get what the source gives a line without an altimeter
        left_out = "bottom-track" if options.get("without_altimeter") == "bottom-track" else "none"
        sparse = {"type": "sparse.degraded", "options": {"source": sparse_type, "source_options": options,
                                                          "fraction": spec["sparse_fraction"], "seed": 1, "left_out": left_out}}
    doc = {
        "version": 1, "crs": "auto",
        "reader": {"type": "readers.npz", "options": {"paths": [str(survey / "lines" / "*.npz")]}},
        "sparse_depth": sparse,
        "estimator": spec["estimator"],
        "fuser": spec.get("fuser", {"type": "fusers.weighted"}),
        "grid": {"resolution_m": spec.get("resolution", 0.5)},
        "survey_check": spec.get("survey_check", "blend"),
        "writers": [{"type": "writers.geotiff", "options": {"depth_path": str(out / f"{stem}.tif"),
                                                           "confidence_path": str(out / f"{stem}.conf.tif")}}],
    }
    path = out / f"{stem}.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def run_row(survey: Path, name: str, spec: dict, out: Path) -> Path:
    """Run one row's pipeline on ``survey`` into ``out``; the fused depth raster (its confidence beside it, ``.conf.tif``)."""
    run_pipeline(load_pipeline(pipeline_for(survey, name, spec, out)))
    return out / f"{slug(name)}.tif"


def row_metrics(survey: Path, name: str, spec: dict, out: Path) -> dict:
    """Run one row (:func:`run_row`) and score its fused map, with its confidence, against the survey's terrain."""
    depth = run_row(survey, name, spec, out)
    return metrics(load_comparison(depth, survey / "terrain.tif", depth.with_suffix(".conf.tif")))


def simulated(settings: SimSettings, folder: Path, seed: int, reuse: bool) -> tuple[Path, Path]:
    """The survey folder and its terrain: simulated now, or (``reuse``) the one already there if it matches."""
    manifest = folder / "manifest.json"
    if reuse and manifest.is_file():
        written = json.loads(manifest.read_text())
        if written.get("seed") == seed and written.get("settings") == json.loads(json.dumps(settings.model_dump())):
            return folder, folder / "terrain.tif"
    survey = simulate_survey(settings, folder, seed)
    return survey.out_dir, survey.terrain_path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/results"))
    parser.add_argument("--weights", default="builtin")
    parser.add_argument("--work", type=Path, default=None, help="keep the simulated surveys and rasters here")
    parser.add_argument("--reuse", action="store_true",
                        help="use surveys already in --work whose seed and settings match (only while the simulator is unchanged)")
    parser.add_argument("--rows", default=None,
                        help="run only these rows (names separated by ';'), e.g. for a quick check of one estimator")
    parser.add_argument("--merge", action="store_true",
                        help="with --rows: replace those rows in --out's results.json (same surveys: use --reuse) and keep the others")
    args = parser.parse_args()
    wanted = set(args.rows.split(";")) if args.rows else None
    started = time.perf_counter()
    args.out.mkdir(parents=True, exist_ok=True)
    work = args.work or Path(tempfile.mkdtemp(prefix="sssbathy-ablation-"))
    results: dict[str, dict[str, dict]] = {}
    for key, (preset, seed, overrides) in SURVEYS.items():
        settings, _ = resolve_settings(preset, overrides, seed)
        folder, terrain = simulated(settings, work / key, seed, args.reuse)
        out = work / key / "runs"
        out.mkdir(exist_ok=True)
        results[key] = {}
        for name, spec in runs(args.weights):
            if (key in CORE_ONLY and name not in CORE_ROWS) or (wanted is not None and name not in wanted):
                continue
            t0 = time.perf_counter()
            depth = run_row(folder, name, spec, out)
            comparison = load_comparison(depth, terrain, depth.with_suffix(".conf.tif"))
            m = metrics(comparison)
            m["seconds"] = round(time.perf_counter() - t0, 1)
            results[key][name] = {k: v for k, v in m.items() if k != "error_by_sigma"}
            print(f"{key} {name:<40} MAE {m['mae_m']:.3f} m  RMSE {m['rmse_m']:.3f}  cells {m['cells']}  ({m['seconds']} s)", flush=True)
            if name in ("fcn 100%", "sparse interpolation"):
                plot_evaluation(comparison, m, args.out / f"{key}_{depth.stem}.png", title=f"{key} ({preset}, seed {seed}): {name}")
    total = time.perf_counter() - started
    rerun: list[str] = []
    if args.merge and wanted and (args.out / "results.json").is_file():
        earlier = json.loads((args.out / "results.json").read_text())
        for key, rows in results.items():
            merged = earlier["results"].setdefault(key, {})
            merged.update(rows)  # same row order as before; new rows go last
        results, rerun = earlier["results"], sorted(set(earlier.get("rerun", [])) | wanted)
        total = earlier["seconds"]
    (args.out / "results.json").write_text(json.dumps({"seconds": round(total, 1), "weights": args.weights, "results": results,
                                                       **({"rerun": rerun} if rerun else {})}, indent=1))
    (args.out / "tables.md").write_text(tables(results, total, args.weights, rerun))
    print(f"done in {total / 60:.1f} min; tables in {args.out / 'tables.md'}; run benchmarks/write_results.py for docs/results.md")


def metric_table(results: dict, columns: list[tuple[str, str, str]], extra: dict | None = None) -> list[str]:
    """Markdown rows: one per run, one column per (survey, metric) in ``columns``; ``extra`` adds a last column."""
    keys = list(results)
    names = list(next(iter(results.values())))
    header = ["run"] + [f"{key} {label}" for _, label, _ in columns for key in keys] + ([extra["title"]] if extra else [])
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    for name in names:
        cells = [name]
        for metric, _, fmt in columns:
            cells += [format(results[key][name].get(metric, float("nan")), fmt) if name in results[key] else "-" for key in keys]
        if extra:
            cells.append(extra["values"](name))
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def paper_reference(name: str) -> str:
    """The paper's D1 / D2 MAE for a row, or '-'."""
    paper = PAPER.get(name)
    return " / ".join("-" if v is None else f"{v:.3f}" for v in paper) if paper else "-"


def tables(results: dict, seconds: float, weights: str, rerun: list[str] | None = None) -> str:
    """The Markdown tables of results.md (generated, never typed in), for every survey in ``results``."""
    lines = [f"Generated by `python -m benchmarks.ablation --weights {weights}` in {seconds / 60:.1f} min on this 2-core CPU machine"
             + (f"; rows {', '.join(repr(r) for r in rerun)} run again on the same surveys with `--reuse --rows ... --merge`." if rerun else "."), ""]
    lines += metric_table(results, [("mae_m", "MAE (m)", ".3f"), ("rmse_m", "RMSE", ".3f")],
                          {"title": "paper D1 / D2 MAE", "values": paper_reference})
    lines += [""]
    lines += metric_table(results, [("sigma_informativeness_ratio", "sigma ratio (top / bottom 10 %)", ".2f"),
                                    ("coverage_area_m2", "coverage m^2", ".0f")])
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
