"""Drape a simulated survey on its own terrain and compare with the simulator's per-pixel truth.

    python -m benchmarks.drape_check [--preset tiny] [--seed 5] [--out /tmp/drape-check]

The survey is simulated with zero navigation error and draped with the recorded navigation, so
the comparison measures the draping (and the simulator's own sampling), nothing else. Prints the
absolute depth error over pixels both call seabed, and the share of pixels whose validity code
(seabed, water column, shadow, none) agrees.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from sssbathy.drape import SEABED, drape_line
from sssbathy.formats.npz import load_swath
from sssbathy.raster import Raster
from sssbathy.sim.settings import resolve_settings
from sssbathy.sim.simulate import load_truth, simulate_survey

EXACT_NAV = {"nav_offset_m": 0.0, "nav_walk": 0.0, "nav_noise_m": 0.0, "heading_noise_deg": 0.0}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="tiny")
    parser.add_argument("--seed", type=int, default=5)
    parser.add_argument("--out", type=Path, default=Path("/tmp/sssbathy-drape-check"))
    args = parser.parse_args()
    settings, _ = resolve_settings(args.preset, dict(EXACT_NAV), args.seed)
    survey = simulate_survey(settings, args.out, args.seed)
    terrain = Raster.open(survey.terrain_path)
    errors, agree, pixels, seconds = [], [], 0, 0.0
    for npz, truth_path in zip(survey.lines_npz, survey.truth):
        swath, truth = load_swath(npz), load_truth(truth_path)
        started = time.perf_counter()
        draped = drape_line(swath, terrain)
        seconds += time.perf_counter() - started
        for side in ("port", "starboard"):
            both = (draped.code[side] == SEABED) & (truth[f"{side}_code"] == SEABED)
            errors.append(np.abs(draped.depth_m[side][both] - truth[f"{side}_depth_m"][both]))
            agree.append(float(np.mean(draped.code[side] == truth[f"{side}_code"])))
            pixels += draped.code[side].size
    e = np.concatenate(errors)
    print(f"preset {args.preset}, seed {args.seed}: {len(survey.lines_npz)} lines, {pixels} pixels, draped in {seconds:.1f} s")
    print(f"abs depth error over {e.size} seabed pixels: median {np.median(e) * 1000:.1f} mm, "
          f"95% {np.percentile(e, 95) * 1000:.1f} mm, 99% {np.percentile(e, 99) * 1000:.1f} mm, max {e.max():.2f} m")
    print(f"validity code agrees on {100 * np.mean(agree):.2f}% of pixels")


if __name__ == "__main__":
    main()
