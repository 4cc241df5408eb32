"""sparse.nadir altitude error on simulated surveys with known truth, across noise levels.

    python benchmarks/nadir_noise.py [--seed 3]

For each electronic-noise level (relative to the median seabed return) and speckle setting, a
`tiny` survey is simulated and bottom-tracked; the error is against the true altitude under the
sonar (true terrain depth at the true position minus the sensor depth). The simulated beam covers
nadir, so the geometric default (first echo straight down) applies.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from sssbathy.formats.npz import load_swath
from sssbathy.sim.settings import resolve_settings
from sssbathy.sim.simulate import load_truth, simulate_survey
from sssbathy.sparse.bottom_track import track_bottom

LEVELS = [(0.01, 8.0), (0.05, 4.0), (0.1, 2.0), (0.2, 1.0), (0.4, 1.0)]


def errors_for(noise: float, looks: float, seed: int, root: Path) -> np.ndarray:
    settings, _ = resolve_settings("tiny", {"noise_level": noise, "looks": looks, "beam_tilt_deg": 30.0,
                                            "beam_width_deg": 60.0, "altimeter_dropout": 0.0}, seed)
    survey = simulate_survey(settings, root / f"n{noise}", seed)
    errs = []
    for npz, truth_path in zip(survey.lines_npz, survey.truth):
        swath, truth = load_swath(npz), load_truth(truth_path)
        true_altitude = truth["nadir_depth_m"] - swath.sensor_depth_m
        tracked = track_bottom(swath).altitude_m
        errs.append(tracked - true_altitude)
    return np.concatenate(errs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=3)
    args = parser.parse_args()
    print(f"{'noise':>6} {'looks':>6} {'pings':>6} {'tracked %':>9} {'median |err| m':>15} {'95% |err| m':>12} {'bias m':>8}")
    with tempfile.TemporaryDirectory() as tmp:
        for noise, looks in LEVELS:
            e = errors_for(noise, looks, args.seed, Path(tmp))
            ok = np.isfinite(e)
            a = np.abs(e[ok])
            print(f"{noise:6.2f} {looks:6.1f} {e.size:6d} {100 * ok.mean():9.1f} {np.median(a):15.3f} {np.percentile(a, 95):12.3f} {np.median(e[ok]):8.3f}")


if __name__ == "__main__":
    main()
