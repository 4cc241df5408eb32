"""sparse.nadir altitude error on simulated surveys with known truth, across noise levels.

    python -m benchmarks.nadir_noise [--seed 3] [--methods ping,path]

For each electronic-noise level (relative to the median seabed return) and speckle setting, a
`tiny` survey is simulated and bottom-tracked; the error is against the true altitude under the
sonar (true terrain depth at the true position minus the sensor depth). The simulated beam covers
nadir, so the geometric default (first echo straight down) applies. Each tracker method
(``TrackerSettings.method``) is scored on the same simulated surveys.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from sssbathy.formats.npz import load_swath
from sssbathy.sim.settings import resolve_settings
from sssbathy.sim.simulate import load_truth, simulate_survey
from sssbathy.sparse.bottom_track import TRACKER_METHODS, TrackerSettings, track_bottom

LEVELS = [(0.01, 8.0), (0.05, 4.0), (0.1, 2.0), (0.2, 1.0), (0.4, 1.0)]


def errors_for(noise: float, looks: float, seed: int, root: Path, methods: list[str]) -> dict[str, np.ndarray]:
    settings, _ = resolve_settings("tiny", {"noise_level": noise, "looks": looks, "beam_tilt_deg": 30.0,
                                            "beam_width_deg": 60.0, "altimeter_dropout": 0.0}, seed)
    survey = simulate_survey(settings, root / f"n{noise}", seed)
    errs: dict[str, list[np.ndarray]] = {method: [] for method in methods}
    for npz, truth_path in zip(survey.lines_npz, survey.truth):
        swath, truth = load_swath(npz), load_truth(truth_path)
        true_altitude = truth["nadir_depth_m"] - swath.sensor_depth_m
        for method in methods:
            errs[method].append(track_bottom(swath, TrackerSettings(method=method)).altitude_m - true_altitude)
    return {method: np.concatenate(e) for method, e in errs.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--methods", default=",".join(TRACKER_METHODS), help="tracker methods, comma-separated")
    args = parser.parse_args()
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    print("| method | noise | looks | pings | tracked % | median abs. error (m) | 95 % (m) | bias (m) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    with tempfile.TemporaryDirectory() as tmp:
        for noise, looks in LEVELS:
            for method, e in errors_for(noise, looks, args.seed, Path(tmp), methods).items():
                ok = np.isfinite(e)
                a = np.abs(e[ok])
                print(f"| {method} | {noise:.2f} | {looks:.0f} | {e.size} | {100 * ok.mean():.1f} | {np.median(a):.3f} | "
                      f"{np.percentile(a, 95):.3f} | {np.median(e[ok]):+.3f} |")


if __name__ == "__main__":
    main()
