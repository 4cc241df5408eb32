"""Time and memory of the reduce and the writers for a large grid: by default a 5 x 5 km survey at 0.5 m (10^8 cells).

    python -m benchmarks.big_grid [--km 5] [--resolution 0.5] [--out DIR] [--writers geotiff,bag,coverage,quicklook]

No network and no sonar data: the lines are synthetic strips of placed points (a 100 m swath,
lines 100 m apart, east-west, one point per cell of each line's swath with a gently sloping
seabed), so that what is measured is the part of a run that grows with the surveyed area. Each
line's points go into a fuser of their own (``fusers.weighted``, as a line task does) and are
merged in line order into the survey's fuser (the reduce, its sums on disk as in a run); then the final grid is assembled and
each writer writes it (their real stages, COG GeoTIFFs etc.). Prints, after each phase, its
seconds, this process's resident memory and its high-water mark so far (``VmHWM``).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np
from pyproj import CRS

from sssbathy.fusers.cellwise import WeightedFuser, WeightedOptions
from sssbathy.memory import peak_resident_mb
from sssbathy.products import PlacedPoints, RunSummary
from sssbathy.stages.base import GridSpec, RunContext
from sssbathy.writers.bag import BagOptions, BagWriter
from sssbathy.writers.coverage import CoverageOptions, CoverageWriter
from sssbathy.writers.geotiff import GeoTiffOptions, GeoTiffWriter
from sssbathy.writers.quicklook import QuicklookOptions, QuicklookWriter

SWATH_M = 100.0  # both sides of a 50 m range
CRS_UTM = CRS.from_epsg(32633)
ORIGIN = (500_000.0, 6_500_000.0)


def resident_mb() -> float:
    """This process's resident memory now (VmRSS), MB."""
    with open("/proc/self/status", encoding="ascii") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def line_points(index: int, km: float, resolution: float) -> PlacedPoints:
    """One east-west line's points: a cell-centred point for every cell of its swath, depth 20 m
    sloping 1 % to the east, sigma 0.2 m; the swaths of neighbouring lines touch."""
    xs = ORIGIN[0] + (np.arange(int(km * 1000 / resolution)) + 0.5) * resolution
    ys = ORIGIN[1] + index * SWATH_M + (np.arange(int(SWATH_M / resolution)) + 0.5) * resolution
    x, y = np.meshgrid(xs, ys)
    x, y = x.ravel(), y.ravel()
    depth = 20.0 + 0.01 * (x - ORIGIN[0])
    return PlacedPoints(x, y, depth, np.full_like(x, 0.2))


def writer_stages(names: list[str], out: Path, context: RunContext) -> list:
    """The writer stages named, writing into ``out``."""
    made = {
        "geotiff": lambda: GeoTiffWriter(GeoTiffOptions(depth_path=out / "depth.tif", uncertainty_path=out / "uncertainty.tif",
                                                        count_path=out / "count.tif"), context),
        "bag": lambda: BagWriter(BagOptions(path=out / "depth.bag"), context),
        "coverage": lambda: CoverageWriter(CoverageOptions(path=out / "coverage.gpkg"), context),
        "quicklook": lambda: QuicklookWriter(QuicklookOptions(path=out / "quicklook.png"), context),
    }
    return [made[name]() for name in names]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--km", type=float, default=5.0, help="side of the square survey, km")
    parser.add_argument("--resolution", type=float, default=0.5, help="cell size, m")
    parser.add_argument("--out", type=Path, default=None, help="where the outputs go (default: a temporary folder)")
    parser.add_argument("--writers", default="geotiff,bag,coverage,quicklook")
    args = parser.parse_args()
    report: dict = {"km": args.km, "resolution_m": args.resolution, "phases": {}}

    def phase(name: str, started: float, **extra: object) -> None:
        report["phases"][name] = {"seconds": round(time.perf_counter() - started, 1), "resident_mb": round(resident_mb()),
                                  "peak_mb": round(peak_resident_mb()), **extra}
        print(name, json.dumps(report["phases"][name]), flush=True)

    context = RunContext(crs=CRS_UTM)
    grid = GridSpec(args.resolution, max_cells=10**9)
    lines = int(np.ceil(args.km * 1000 / SWATH_M))
    started = time.perf_counter()
    scratch = tempfile.TemporaryDirectory(prefix="sssbathy-tiles-")
    survey = WeightedFuser(WeightedOptions(), context, grid)
    survey.keep_on_disk(Path(scratch.name) / "survey")  # as sssbathy run keeps the survey's sums
    largest_line_mb = 0.0
    for index in range(lines):
        fused = WeightedFuser(WeightedOptions(), context, grid)  # a line task's own fuser
        fused.add(line_points(index, args.km, args.resolution))
        largest_line_mb = max(largest_line_mb, fused.accumulator.memory_bytes / 1e6)
        survey.merge(fused)  # the reduce, in line order
    phase("lines fused and merged", started, lines=lines, tiles_on_disk_mb=round(survey.accumulator.tile_bytes / 1e6),
          largest_line_tiles_mb=round(largest_line_mb))
    started = time.perf_counter()
    fused_grid = survey.result()
    assert fused_grid is not None
    rows, cols = fused_grid.shape
    phase("final grid assembled", started, cells=rows * cols, with_depth=int(np.isfinite(fused_grid.depth_m).sum()))
    scratch.cleanup()
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out or Path(tmp)
        out.mkdir(parents=True, exist_ok=True)
        summary = RunSummary(grid=fused_grid)
        for writer in writer_stages(args.writers.split(","), out, context):
            started = time.perf_counter()
            written = writer.finish(fused_grid, summary)
            phase(f"{writer.name}", started, mb_written=round(sum(p.stat().st_size for p in written) / 1e6, 1))
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
