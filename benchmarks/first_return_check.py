"""How far the bottom tracker's first-return pick lies from the simulator's true first return, per ping.

    python -m benchmarks.first_return_check /tmp/ablation_new/D1 /tmp/ablation_new/D2 /tmp/ablation_new/D3

For each simulated survey folder (lines/, truth/; e.g. from ``benchmarks/ablation.py --work``), the
true first return of a ping is the nearest range bin, on either side, that the simulator does not
mark as water column. Prints, for sparse.nadir's default (path) tracker, which is also what
estimators.fcn blanks the water column with (``WATER_COLUMN_TRACKER``), the per-ping tracker
(``tracker: ping``) and the stricter per-ping settings estimators.fcn used before, the median signed error
(positive: picked late) and the share of pings picked more than 0.5 m late or early. An early pick
is the harmful one for blanking: it keeps water-column pixels. Then the altitude that
sparse.nadir measures with each tracker (a beam reaching the nadir), against the true
altitude (the simulator's nadir depth less the sensor depth), beside the simulated altimeter's.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from sssbathy.formats.npz import load_swath
from sssbathy.sim.simulate import load_truth
from sssbathy.sim.sonar import WATER_COLUMN
from sssbathy.sparse.bottom_track import TrackerSettings, track_bottom
from sssbathy.swath import Swath

# estimators.fcn's WATER_COLUMN_TRACKER is the default (path) tracker since session 11; the third
# row is the strict per-ping setting it used before.
TRACKERS = {"sparse.nadir default (path)": TrackerSettings(), "sparse.nadir tracker: ping": TrackerSettings(method="ping"),
            "water-column blanking (ping, strict)": TrackerSettings(method="ping", edge_fraction=0.7, ping_smoothing=11)}


def true_first_return(swath: Swath, truth: dict[str, np.ndarray]) -> np.ndarray:
    """Slant range (m) of each ping's first bin that is not water column, the nearer of the two sides."""
    r = (np.arange(swath.n_samples) + 0.5) / swath.n_samples * swath.slant_range_m[:, None]
    sides = []
    for side in ("port", "starboard"):
        seabed = truth[f"{side}_code"] != WATER_COLUMN
        first = np.argmax(seabed, axis=1)
        sides.append(np.where(seabed.any(axis=1), r[np.arange(len(first)), first], np.nan))
    return np.fmin(*sides)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("surveys", nargs="+", type=Path)
    args = parser.parse_args()
    lines = []
    per_survey: dict[str, slice] = {}
    for survey in args.surveys:
        first = len(lines)
        for path in sorted((survey / "lines").glob("*.npz")):
            swath = load_swath(path)
            truth = load_truth(survey / "truth" / path.name)
            lines.append((swath, true_first_return(swath, truth), truth["nadir_depth_m"] - swath.sensor_depth_m))
        per_survey[survey.name] = slice(first, len(lines))
    print(f"{len(lines)} lines, {sum(s.n_pings for s, _, _ in lines)} pings")
    print("| settings | median error (m) | late > 0.5 m | early > 0.5 m | no pick |")
    print("| --- | --- | --- | --- | --- |")
    tracks: dict[str, list] = {}
    seconds: dict[str, float] = {}
    for name, settings in TRACKERS.items():
        started = time.perf_counter()
        tracks[name] = [track_bottom(swath, settings) for swath, _, _ in lines]
        seconds[name] = time.perf_counter() - started
    for name, per_line in tracks.items():
        error = np.concatenate([track.first_return_m - truth for track, (_, truth, _) in zip(per_line, lines)])
        print(f"| {name} | {np.nanmedian(error):+.3f} | {np.mean(error > 0.5):.1%} | {np.mean(error < -0.5):.1%} | {np.mean(np.isnan(error)):.1%} |")
    print("\n| survey | tracker | first return: median error (m) | early > 1 m | late > 1 m "
          "| altitude: median abs. error (m) | off by more than 1 m |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for survey, part in per_survey.items():
        for name in list(TRACKERS)[:2]:
            pairs = list(zip(tracks[name][part], lines[part]))
            error = np.concatenate([track.first_return_m - truth for track, (_, truth, _) in pairs])
            off = np.concatenate([track.altitude_m - altitude for track, (_, _, altitude) in pairs])
            off = np.abs(off[np.isfinite(off)])
            print(f"| {survey} | {name} | {np.nanmedian(error):+.3f} | {np.mean(error < -1):.1%} | {np.mean(error > 1):.1%} "
                  f"| {np.median(off):.3f} | {np.mean(off > 1):.1%} |")
    print("\n| altitude | median abs. error | 95 % abs. error | bias | off by more than 1 m |")
    print("| --- | --- | --- | --- | --- |")
    altitudes = {name: [track.altitude_m for track in tracks[name]] for name in list(TRACKERS)[:2]}
    altitudes["sparse.altimeter (the simulated altimeter)"] = [swath.altitude_m for swath, _, _ in lines]
    for name, per_line in altitudes.items():
        error = np.concatenate([measured - altitude for measured, (_, _, altitude) in zip(per_line, lines)])
        error = error[np.isfinite(error)]
        print(f"| {name} | {np.median(np.abs(error)):.3f} m | {np.percentile(np.abs(error), 95):.3f} m | "
              f"{np.mean(error):+.3f} m | {np.mean(np.abs(error) > 1):.1%} |")

    pings = sum(swath.n_pings for swath, _, _ in lines)
    print("\n| tracker | seconds | pings per second (both sides) |\n| --- | --- | --- |")
    for name, value in seconds.items():
        print(f"| {name} | {value:.1f} | {pings / value:,.0f} |")


if __name__ == "__main__":
    main()
