"""How far the bottom tracker's first-return pick lies from the simulator's true first return, per ping.

    python benchmarks/first_return_check.py /tmp/ablation_new/D1 /tmp/ablation_new/D2 /tmp/ablation_new/D3

For each simulated survey folder (lines/, truth/; e.g. from ``benchmarks/ablation.py --work``), the
true first return of a ping is the nearest range bin, on either side, that the simulator does not
mark as water column. Prints, for sparse.bottom_track's default settings and for the stricter ones
estimators.fcn blanks the water column with (``WATER_COLUMN_TRACKER``), the median signed error
(positive: picked late) and the share of pings picked more than 0.5 m late or early. An early pick
is the harmful one for blanking: it keeps water-column pixels.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from sssbathy.estimators.fcn import WATER_COLUMN_TRACKER
from sssbathy.formats.npz import load_swath
from sssbathy.sim.simulate import load_truth
from sssbathy.sim.sonar import WATER_COLUMN
from sssbathy.sparse.bottom_track import TrackerSettings, track_bottom
from sssbathy.swath import Swath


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
    for survey in args.surveys:
        for path in sorted((survey / "lines").glob("*.npz")):
            swath = load_swath(path)
            lines.append((swath, true_first_return(swath, load_truth(survey / "truth" / path.name))))
    print(f"{len(lines)} lines, {sum(s.n_pings for s, _ in lines)} pings")
    print("| settings | median error (m) | late > 0.5 m | early > 0.5 m | no pick |")
    print("| --- | --- | --- | --- | --- |")
    for name, settings in (("sparse.bottom_track defaults", TrackerSettings()), ("water-column blanking", WATER_COLUMN_TRACKER)):
        error = np.concatenate([track_bottom(swath, settings).first_return_m - truth for swath, truth in lines])
        print(f"| {name} | {np.nanmedian(error):+.3f} | {np.mean(error > 0.5):.1%} | {np.mean(error < -0.5):.1%} | {np.mean(np.isnan(error)):.1%} |")


if __name__ == "__main__":
    main()
