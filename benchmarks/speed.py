"""Throughput of each stage, the real-time factor of a whole run, peak memory, and fusion against GMT blockmean.

    python -m benchmarks.speed [--lines 8] [--samples 2048] [--weights builtin]
    python -m benchmarks.speed --campaign docs/results/campaign.json --lines 32 [--samples 1024] [--survey-check off]

Simulates a survey (flat-lake terrain, 50 m range, --samples per side), then in this process:
XTF read (pings/s), association (soundings/s), FCN inference (windows/s), fusion (points/s),
GeoTIFF write (MB/s); then the whole pipeline (XTF -> altimeter -> FCN -> weighted fusion ->
GeoTIFF) in a child process, timed, with its peak memory (each process's own high-water mark), once on the survey and
once on a survey with twice the lines. Fusion is compared with `gmt blockmean -W` on the same
points (binary input, same 0.5 m cells), when GMT is installed (Debian package gmt).
"""

from __future__ import annotations

import argparse
import datetime
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from sssbathy.association import associate, concat_soundings
from sssbathy.estimators.fcn import FcnEstimator, FcnOptions
from sssbathy.fusers.accumulator import CellAccumulator
from sssbathy.geometry import place
from sssbathy.products import SparseDepth
from sssbathy.readers.xtf import XtfOptions, XtfReader
from sssbathy.sim.settings import resolve_settings
from sssbathy.sim.simulate import simulate_survey
from sssbathy.sparse.altimeter import AltimeterOptions, AltimeterSource
from sssbathy.stages.base import RunContext
from sssbathy.writers.geotiff import write_raster

PIPELINE = """version: 1
crs: auto
reader: {{type: readers.xtf, options: {{paths: ["{lines}/*.xtf"]}}}}
sparse_depth: {{type: sparse.altimeter}}
estimator: {{type: estimators.fcn, options: {{weights: {weights}}}}}
fuser: {{type: fusers.weighted}}
grid: {{resolution_m: 0.5}}
survey_check: {survey_check}
writers: [{{type: writers.geotiff, options: {{depth_path: "{out}/depth.tif", confidence_path: "{out}/confidence.tif"}}}}]
"""


def simulate(root: Path, lines: int, samples: int) -> Path:
    overrides = {"lines": lines, "crossing_lines": 0, "samples": samples, "width_m": 20.0 * lines + 80.0, "height_m": 200.0,
                 "line_spacing_m": 20.0}
    settings, _ = resolve_settings("flat-lake", overrides, seed=77)
    return simulate_survey(settings, root, seed=77).out_dir


WHOLE_RUN = """
import sys, time
from pathlib import Path
from sssbathy.memory import peak_resident_mb
from sssbathy.pipeline import load_pipeline, run_pipeline
from sssbathy.pipeline.executors import Execution

if __name__ == "__main__":  # worker processes import this module again
    t = time.perf_counter()
    s = run_pipeline(load_pipeline(Path(sys.argv[1])), Execution(executor=sys.argv[2], workers=int(sys.argv[3]) or None))
    elapsed = time.perf_counter() - t
    # Each process's own high-water mark (ru_maxrss would carry this benchmark's size across exec).
    print(elapsed, sum(l["duration_s"] for l in s.lines), peak_resident_mb(), max(l["worker_peak_mb"] for l in s.lines),
          sum(l["pings"] for l in s.lines), sum(l["points"] for l in s.lines))
"""


def whole_run(survey: Path, weights: str, out: Path, survey_check: str = "blend", executor: str = "local",
              workers: int = 0) -> dict:
    """``sssbathy run`` of the survey in a fresh process: seconds, peak memory (the run's process
    and, with workers, the largest worker), real-time factor."""
    out.mkdir(parents=True, exist_ok=True)
    pipeline = out / "pipeline.yaml"
    pipeline.write_text(PIPELINE.format(lines=survey / "lines", weights=weights, out=out, survey_check=survey_check))
    script = out / "whole_run.py"
    script.write_text(WHOLE_RUN)
    result = subprocess.run([sys.executable, str(script), str(pipeline), executor, str(workers)], capture_output=True,
                            text=True, check=True)
    seconds, duration, peak_mb, worker_peak_mb, pings, points = result.stdout.split()[-6:]
    report = {"seconds": float(seconds), "survey_s": float(duration), "peak_mb": float(peak_mb),
              "pings": int(pings), "points": int(points), "real_time_factor": float(duration) / float(seconds)}
    if executor != "local":
        report.update(executor=executor, workers=workers, worker_peak_mb=float(worker_peak_mb))
    return report


def campaign(args: argparse.Namespace) -> None:
    """The whole run on a survey of ``--lines`` lines with each executor, and with processes on one
    of twice the lines (memory per worker bounded by a line, not the survey)."""
    with tempfile.TemporaryDirectory() as tmp:
        keep = args.work or Path(tmp)
        survey = keep / "campaign" if (keep / "campaign" / "manifest.json").is_file() else simulate(keep / "campaign", args.lines, args.samples)
        report: dict = {"date": datetime.date.today().isoformat(), "lines": args.lines, "samples_per_side": args.samples,
                        "survey_check": args.survey_check, "runs": {}}
        for executor, workers in (("local", 0), ("processes", 2), ("dask", 2)):
            label = executor if executor == "local" else f"{executor} ({workers} workers)"
            report["runs"][label] = whole_run(survey, args.weights, Path(tmp) / executor, args.survey_check, executor, workers)
            print(label, json.dumps(report["runs"][label]), flush=True)
        bigger = keep / "campaign2" if (keep / "campaign2" / "manifest.json").is_file() else simulate(keep / "campaign2", 2 * args.lines, args.samples)
        report["processes, twice the lines"] = whole_run(bigger, args.weights, Path(tmp) / "twice", args.survey_check, "processes", 2)
    print(json.dumps(report, indent=1))
    args.campaign.write_text(json.dumps(report, indent=1) + "\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lines", type=int, default=8)
    parser.add_argument("--samples", type=int, default=2048)
    parser.add_argument("--weights", default="builtin")
    parser.add_argument("--work", type=Path, default=None, help="keep (and reuse) the simulated surveys here")
    parser.add_argument("--whole-run-only", type=Path, default=None, metavar="JSON",
                        help="only the whole run, with the survey check on (the default) and off, written to JSON")
    parser.add_argument("--campaign", type=Path, default=None, metavar="JSON",
                        help="only the whole run with each executor (local, processes, dask) on --lines lines, to JSON")
    parser.add_argument("--survey-check", default="blend", choices=["blend", "report", "off"],
                        help="the survey check in --campaign runs")
    args = parser.parse_args()
    if args.campaign is not None:
        campaign(args)
        return
    if args.whole_run_only is not None:
        with tempfile.TemporaryDirectory() as tmp:
            keep = args.work or Path(tmp)
            survey = keep / "survey" if (keep / "survey" / "manifest.json").is_file() else simulate(keep / "survey", args.lines, args.samples)
            report = {"lines": args.lines, "samples_per_side": args.samples,
                      **{f"whole_run_check_{mode}": whole_run(survey, args.weights, Path(tmp) / mode, mode) for mode in ("blend", "off")}}
        print(json.dumps(report, indent=1))
        args.whole_run_only.write_text(json.dumps(report, indent=1) + "\n")
        return
    report: dict = {"lines": args.lines, "samples_per_side": args.samples}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        keep = args.work or root
        survey = keep / "survey" if (keep / "survey" / "manifest.json").is_file() else simulate(keep / "survey", args.lines, args.samples)
        files = sorted((survey / "lines").glob("*.xtf"))
        ctx = RunContext(crs=None)
        reader = XtfReader(XtfOptions(paths=["x"]), ctx)
        t = time.perf_counter()
        swaths = [reader.read(p) for p in files]
        read_s = time.perf_counter() - t
        pings = sum(s.n_pings for s in swaths)
        report["xtf_read_pings_per_s"] = pings / read_s
        from sssbathy.crs import auto_crs

        crs = auto_crs(swaths[0].x, swaths[0].y, swaths[0].crs)
        swaths = [s.to_crs(crs) for s in swaths]
        ctx.crs = crs
        source = AltimeterSource(AltimeterOptions(), ctx)
        own = [source.soundings(s) for s in swaths]
        everything = concat_soundings(own)
        t = time.perf_counter()
        images = [associate(s, everything) for s in swaths]
        assoc_s = time.perf_counter() - t
        report["association_soundings_per_s"] = everything.count * len(swaths) / assoc_s
        estimator = FcnEstimator(FcnOptions(weights=args.weights), ctx)
        estimator.members()
        t = time.perf_counter()
        estimates = [estimator.estimate(s, SparseDepth(o, i)) for s, o, i in zip(swaths[:2], own[:2], images[:2])]
        fcn_s = time.perf_counter() - t
        window = int(estimator.members()[0].meta["window_pings"])
        windows = sum(2 * int(np.ceil(s.n_pings / (window * (1 - 0.5)))) for s in swaths[:2]) * len(estimator.members())
        report["fcn_windows_per_s"] = windows / fcn_s
        points = [place(s, e) for s, e in zip(swaths[:2], estimates)]
        x = np.concatenate([p.x for p in points]); y = np.concatenate([p.y for p in points])
        z = np.concatenate([p.depth_m for p in points]); w = 1.0 / np.concatenate([p.sigma_m for p in points]) ** 2
        acc = CellAccumulator(0.5)
        t = time.perf_counter()
        acc.add(x, y, z, w, w)
        grid = acc.grid(crs)
        fuse_s = time.perf_counter() - t
        report["fusion_points"] = int(x.size)
        report["fusion_points_per_s"] = x.size / fuse_s
        t = time.perf_counter()
        write_raster(root / "d.tif", np.nan_to_num(grid.depth_m, nan=-9999.0), grid, "depth", {})
        report["geotiff_write_mb_per_s"] = grid.depth_m.nbytes / 1e6 / (time.perf_counter() - t)
        if shutil.which("gmt"):
            table = np.c_[x, y, z, w].astype(np.float64)
            table.tofile(root / "points.bin")
            # GMT wants the region on the cell lattice: snap outward to multiples of 0.5 m.
            lo_x, hi_x = np.floor(x.min() / 0.5) * 0.5, np.ceil(x.max() / 0.5) * 0.5
            lo_y, hi_y = np.floor(y.min() / 0.5) * 0.5, np.ceil(y.max() / 0.5) * 0.5
            region = f"{lo_x:.1f}/{hi_x:.1f}/{lo_y:.1f}/{hi_y:.1f}"
            t = time.perf_counter()
            with open(root / "gmt.bin", "wb") as sink:
                subprocess.run(["gmt", "blockmean", str(root / "points.bin"), "-bi4d", "-bo3d", f"-R{region}", "-I0.5", "-W"],
                               stdout=sink, check=True)
            gmt_s = time.perf_counter() - t
            gmt_cells = (root / "gmt.bin").stat().st_size // 32  # -W writes x, y, z, w
            if gmt_cells == 0:
                raise RuntimeError("gmt blockmean wrote no cells")
            report["gmt_cells"] = int(gmt_cells)
            report["sssbathy_cells"] = int((grid.count > 0).sum())
            report["gmt_blockmean_s"] = gmt_s
            report["sssbathy_fusion_s"] = fuse_s
            report["fusion_speedup_vs_gmt"] = gmt_s / fuse_s
        report["whole_run"] = whole_run(survey, args.weights, root / "run1")
        bigger = keep / "survey2" if (keep / "survey2" / "manifest.json").is_file() else simulate(keep / "survey2", 2 * args.lines, args.samples)
        report["whole_run_twice_the_lines"] = whole_run(bigger, args.weights, root / "run2")
    print(json.dumps(report, indent=1))
    out = Path(__file__).resolve().parents[1] / "docs" / "results" / "speed.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
