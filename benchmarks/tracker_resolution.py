"""The bottom tracker on the same seabed recorded with few and with many samples per side.

    python -m benchmarks.tracker_resolution [--work DIR] [--reuse]

Simulates three small surveys, each twice with only the sample count changed (same seed, same
seabed, same navigation):

- "gothenburg, weak echo": the gothenburg preset's sonar, whose beam barely lights the seabed
  under the track (2 lines, 1,024 and 6,000 samples over 50 m);
- "tiny, clean echo" and "tiny, noisy": the `tiny` preset with a beam covering nadir, electronic
  noise 0.01 (8 looks) and 0.4 (1 look) of the median seabed return (256 and 1,536 samples over
  20 m), as in benchmarks/nadir_noise.py.

Each line is bottom-tracked by the default path tracker (three samples of range smoothing), the
path tracker with 0.15 m of range smoothing instead (``TrackerSettings.range_smoothing_m``: the
same length as three samples at 1,024 over 50 m), and the per-ping tracker; printed are the median
signed altitude error (positive: too deep) against the simulator's true altitude, the 95th
percentile of its absolute value, the share of pings off by more than 1 m, and the speed (pings
per second, both sides, this machine). Then the real Iver2 line (1,024 samples over 30 m)
cross-calibrated as in docs/sparse.md, for the two path settings.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from sssbathy.formats.npz import load_swath
from sssbathy.sim.settings import resolve_settings
from sssbathy.sim.simulate import load_truth, simulate_survey
from sssbathy.sparse.bottom_track import TrackerSettings, track_bottom
from sssbathy.sparse.nadir import nadir_report

ROOT = Path(__file__).resolve().parents[1]
CLEAN_BEAM = {"beam_tilt_deg": 30.0, "beam_width_deg": 60.0, "altimeter_dropout": 0.0}
# name -> (preset, settings, seed, sample counts)
SURVEYS = {
    "gothenburg, weak echo": ("gothenburg", {"lines": 2, "crossing_lines": 0, "height_m": 150.0}, 1201, (1024, 6000)),
    "tiny, clean echo": ("tiny", {"noise_level": 0.01, "looks": 8.0, **CLEAN_BEAM}, 3, (256, 1536)),
    "tiny, noisy": ("tiny", {"noise_level": 0.4, "looks": 1.0, **CLEAN_BEAM}, 3, (256, 1536)),
}
TRACKERS = {
    "path (default, 3 samples)": TrackerSettings(),
    "path, 0.15 m smoothing": TrackerSettings(range_smoothing_m=0.15),
    "ping": TrackerSettings(method="ping"),
}


def survey_folder(work: Path, name: str, samples: int, reuse: bool) -> Path:
    """Simulate (or, with ``reuse``, find) one survey of ``SURVEYS`` at ``samples`` per side."""
    preset, overrides, seed, _ = SURVEYS[name]
    folder = work / f"{name.split(',')[0]}_{seed}_{samples}_{overrides.get('noise_level', 'default')}"
    if not (reuse and (folder / "lines").is_dir()):
        settings, _ = resolve_settings(preset, {**overrides, "samples": samples}, seed)
        simulate_survey(settings, folder, seed)
    return folder


def score(folder: Path, settings: TrackerSettings) -> tuple[np.ndarray, float]:
    """Altitude errors of every ping of the survey in ``folder``, and pings per second."""
    errors, seconds, pings = [], 0.0, 0
    for path in sorted((folder / "lines").glob("*.npz")):
        swath, truth = load_swath(path), load_truth(folder / "truth" / path.name)
        started = time.perf_counter()
        track = track_bottom(swath, settings)
        seconds += time.perf_counter() - started
        pings += swath.n_pings
        errors.append(track.altitude_m - (truth["nadir_depth_m"] - swath.sensor_depth_m))
    return np.concatenate(errors), pings / max(seconds, 1e-9)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--work", type=Path, help="keep the simulated surveys here (default: a temporary folder)")
    parser.add_argument("--reuse", action="store_true", help="use surveys already simulated in --work")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as temporary:
        work = args.work or Path(temporary)
        print("| survey | samples per side | tracker | median error (m) | 95 % abs error (m) | off > 1 m | pings / s |")
        print("| --- | --- | --- | --- | --- | --- | --- |")
        for name, (_, _, _, counts) in SURVEYS.items():
            for samples in counts:
                folder = survey_folder(work, name, samples, args.reuse)
                for tracker, settings in TRACKERS.items():
                    errors, speed = score(folder, settings)
                    found = np.abs(errors[np.isfinite(errors)])
                    print(f"| {name} | {samples} | {tracker} | {np.nanmedian(errors):+.3f} | {np.percentile(found, 95):.3f} | "
                          f"{np.mean(found > 1.0):.1%} | {speed:,.0f} |", flush=True)
        print()
        print("| real line | tracker | beam edge per half (deg) | cross-calibrated median abs diff (m) |")
        print("| --- | --- | --- | --- |")
        for tracker in ("path (default, 3 samples)", "path, 0.15 m smoothing"):
            report = nadir_report(ROOT / "examples" / "data" / "scotsman-iver2.xtf", Path(temporary) / "nadir.png",
                                  TRACKERS[tracker])
            edges = ", ".join(f"{edge:.1f}" for edge in report["beam edge from each half (deg)"])
            print(f"| scotsman-iver2.xtf | {tracker} | {edges} | {report['cross-calibrated']['median_abs_m']:.3f} |")


if __name__ == "__main__":
    main()
