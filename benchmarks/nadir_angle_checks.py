"""Checks on the bottom tracker's first-echo angle on a real XTF line (see docs/sparse.md).

    python -m benchmarks.nadir_angle_checks [../shared/data/xtf/scotsman-iver2.xtf]

Uses the recorded altitude only to *diagnose* (never inside sparse.nadir):
1. is the tracker's excess a factor (a beam-edge angle) or an offset (a time delay)? Fits
   ``first return * cos(pitch) = a * altitude + b`` and prints the ratio and difference by altitude band;
2. can the angle be read from the sidescan alone, through the port/starboard asymmetry of the
   first return as the vehicle rolls (``ln(r_port / r_starboard) = -2 roll cot(edge)``)? Prints the
   fitted angle and a block-bootstrap 90 % interval;
3. is it the pick's place on the echo's rise? Tracks with the pick nearer the leading edge
   (``TrackerSettings.rise_fraction``) and prints the agreement, overall and at low / high altitude;
4. can the pressure depth fix it? While the AUV dives, pressure depth + sin(edge) x track must
   give the seabed; fitting ``depth = a + b t - sin(edge) track`` (a seabed that deepens linearly
   along the line) gives an angle, with a block-bootstrap 90 % interval, and the agreement it
   would reach (the altitude is used only for that last figure).
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

from sssbathy.sparse.bottom_track import TrackerSettings, track_bottom
from sssbathy.sparse.calibration import edge_from_ratio
from sssbathy.sparse.nadir import compare_with_recorded
from sssbathy.formats import read_swath


def main() -> None:
    path = Path(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).resolve().parents[2] / "shared/data/xtf/scotsman-iver2.xtf")
    swath = read_swath(path)
    track = track_bottom(swath)
    first = track.first_return_m * np.cos(np.radians(swath.pitch_deg))
    altitude = swath.altitude_m
    ok = np.isfinite(first) & np.isfinite(altitude)
    (a, b), *_ = np.linalg.lstsq(np.c_[altitude[ok], np.ones(ok.sum())], first[ok], rcond=None)
    print(f"{path.name}: {ok.sum()} pings; first return = {a:.3f} x altitude + {b:.2f} m")
    for lo, hi in [(2, 4), (4, 6), (6, 8), (8, 12)]:
        band = ok & (altitude >= lo) & (altitude < hi)
        if band.any():
            print(f"  altitude {lo}-{hi} m ({band.sum()} pings): ratio {np.median(first[band] / altitude[band]):.3f}, "
                  f"difference {np.median(first[band] - altitude[band]):.2f} m")
    ratio = np.log(track.port_pick_m / track.starboard_pick_m)
    roll = np.radians(swath.roll_deg)
    good = np.flatnonzero(np.isfinite(ratio) & np.isfinite(roll))
    slope = np.polyfit(roll[good], ratio[good], 1)[0]
    corr = np.corrcoef(roll[good], ratio[good])[0, 1]
    slopes = block_bootstrap(good, lambda sel: np.polyfit(roll[sel], ratio[sel], 1)[0])
    angle = lambda s: float(np.degrees(np.arctan(2.0 / max(abs(s), 1e-9))))  # noqa: E731
    lo, hi = sorted(angle(s) for s in np.percentile(slopes, [5, 95]))
    print(f"roll asymmetry: roll {np.degrees(roll[good]).min():.1f} to {np.degrees(roll[good]).max():.1f} deg, "
          f"correlation {corr:.2f}, angle {angle(slope):.0f} deg, 90 % interval {lo:.0f}-{hi:.0f} deg")
    depth_fit(swath, track.altitude_m, altitude)
    for fraction in (0.5, 0.3, 0.1, 0.05):
        tracked = track_bottom(swath, TrackerSettings(method="ping", rise_fraction=fraction)).altitude_m
        agreement = compare_with_recorded(tracked, altitude) or {}
        diff = tracked - altitude
        low, high = np.nanmedian(diff[altitude < 5]), np.nanmedian(diff[altitude > 9])
        print(f"pick at {fraction:.2f} of the rise: median |diff| {agreement.get('median_abs_m', np.nan):.3f} m, "
              f"correlation {agreement.get('correlation', np.nan):.4f}; bias {low:+.2f} m below 5 m altitude, {high:+.2f} m above 9 m")


def block_bootstrap(idx: np.ndarray, statistic: Callable[[np.ndarray], float], block: int = 20, draws: int = 500) -> list[float]:
    """``statistic`` over ``draws`` resamples of ``idx`` made of ``block``-ping runs (seeds 0, 1, ...).

    The picks are smoothed along track, so neighbouring pings are not independent: resample runs
    of pings, not single pings.
    """
    return [statistic(np.concatenate([idx[s : s + block] for s in np.random.default_rng(seed).integers(0, idx.size - block, idx.size // block)]))
            for seed in range(draws)]


def depth_fit(swath, straight_down: np.ndarray, altitude: np.ndarray) -> None:
    """Check 4: sin(edge) from pressure depth and track along a dive, seabed linear in time."""
    t = swath.time_s - swath.time_s[0]
    idx = np.flatnonzero(np.isfinite(straight_down) & np.isfinite(swath.sensor_depth_m))

    def fit(sel: np.ndarray) -> float:
        design = np.c_[np.ones(sel.size), t[sel], straight_down[sel]]
        return float(-np.linalg.lstsq(design, swath.sensor_depth_m[sel], rcond=None)[0][2])

    k = fit(idx)
    lo, hi = np.percentile(block_bootstrap(idx, fit), [5, 95])
    agreement = compare_with_recorded(straight_down * k, altitude) or {}
    print(f"pressure depth along the dive (seabed linear in time): sin(edge) {k:.3f} = {edge_from_ratio(k):.1f} deg, 90 % interval "
          f"{lo:.2f}-{hi:.2f} ({edge_from_ratio(lo):.0f}-{edge_from_ratio(hi):.0f} deg), time and track correlate at "
          f"{np.corrcoef(t[idx], straight_down[idx])[0, 1]:.2f}; with it median |diff| {agreement.get('median_abs_m', np.nan):.3f} m")


if __name__ == "__main__":
    main()
