"""sparse.nadir with a sea-surface echo: sonar depth 0.3-20 m, altitude 2-30 m, several echo strengths.

    python -m benchmarks.surface_echo [--seed 5] [--shallow-seeds 6,7] [--out docs/results/surface_echo.md]
        [--quick] [--work DIR [--reuse]] [--sea-state 2] [--sonar benchmark]

Each case is one simulated 60 m line (a towed sonar at the given depth over a seabed at the given
altitude, +-0.5 m of relief, the simulator's surface echo at sea state 2 (``--sea-state``) with a surface-bounced
seabed copy of 0.15 and receiver blanking to 0.5 m), bottom-tracked with each tracker's default
settings. The beam covers nadir (tilt 30 deg, width 60 deg, as in benchmarks/nadir_noise.py), so
the geometric default (first echo straight down) applies. Errors are against the simulator's
true altitude under the sonar and against the recorded altimeter (2 cm noise, 2 % dropouts).

The sweep: every sonar depth x altitude at echo strength 0.5 (relative to the median seabed
return, at slant range twice the sonar depth), then strengths 0 (no surface echo), 0.2 and 1.0 on
the shallow towed cases (sonar 1-3 m, altitude 2-6 m); ``--shallow-seeds`` repeats the shallow
cases (every strength) on other seeds, i.e. other seabeds, waves and speckle. Prints a markdown
table (also written to ``--out``), the acceptance summary of the shallow cases and how well the
trackers' sigma covers the error at the pings they bridged and beside them. ``--work DIR`` keeps the simulated
lines there and ``--reuse`` tracks the ones already there again (the simulation is most of the time).
``--sonar`` replaces the sonar and its image formation in every case (:data:`SONARS`): another
range and sample count, another speckle, scattering law and gain.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from sssbathy.formats.npz import load_swath
from sssbathy.interpolation import within_reach
from sssbathy.sim.settings import resolve_settings
from sssbathy.sim.simulate import load_truth, simulate_survey
from sssbathy.sparse.bottom_track import TRACKER_METHODS, BottomTrack, TrackerSettings, track_bottom

DEPTHS = (0.3, 1.0, 2.0, 3.0, 5.0, 10.0, 20.0)
ALTITUDES = (2.0, 4.0, 6.0, 10.0, 20.0, 30.0)
SHALLOW_DEPTHS = (1.0, 2.0, 3.0)
SHALLOW_ALTITUDES = (2.0, 4.0, 6.0)
STRENGTHS = (0.0, 0.2, 1.0)
MAIN_STRENGTH = 0.5


SEA_STATE = 2.0

SONARS: dict[str, dict] = {
    "benchmark": {},
    # A 50 m range in 2,048 samples a side, as on the recording in issue #17 (the far range on
    # seabed: an apron beyond the terrain's edge).
    "range-50m": {"range_m": 50.0, "samples": 2048, "apron_m": 20.0},
    # Another image formation: 40 m in 1,500 samples, K-distributed speckle, a mixture scattering
    # law, a 40 log r gain and a strong surface-bounced copy of the seabed.
    "speckled-40m": {"range_m": 40.0, "samples": 1500, "apron_m": 20.0, "scattering_law": "mixture",
                     "speckle": "k_distributed", "tvg_law": "40log", "multipath": 0.3},
}
"""``--sonar``: simulator settings that replace the benchmark's own for every case."""


def case_settings(depth: float, altitude: float, strength: float, seed: int, sea_state: float = SEA_STATE,
                  sonar: str = "benchmark"):
    """Simulation settings of one case (module docs), with the ``sonar``'s settings (:data:`SONARS`)."""
    water = depth + altitude
    overrides = dict(
        lines=1, crossing_lines=0, platform="towed", tow_depth_m=depth, tow_min_altitude_m=0.5,
        min_depth_m=water - 0.5, max_depth_m=water + 0.5, boulders_per_ha=30.0, range_m=max(30.0, 1.5 * water + 10.0),
        samples=1024, beam_tilt_deg=30.0, beam_width_deg=60.0, surface_echo=strength, sea_state=sea_state,
        multipath=0.15, near_blanking_m=0.5, altimeter_dropout=0.02, altimeter_noise_m=0.02,
    ) | SONARS[sonar]
    settings, _ = resolve_settings("tiny", overrides, seed)
    return settings


def score(errors: np.ndarray) -> tuple[float, float, float]:
    """Tracked share, median absolute error and share off by more than 0.5 m (of all pings: untracked count as off)."""
    ok = np.isfinite(errors)
    if not ok.any():
        return 0.0, float("nan"), 1.0
    off = ~ok | (np.abs(np.nan_to_num(errors, nan=np.inf)) > 0.5)
    return float(ok.mean()), float(np.median(np.abs(errors[ok]))), float(off.mean())


def run_case(depth: float, altitude: float, strength: float, seed: int, root: Path, reuse: bool = False,
             sea_state: float = SEA_STATE, sonar: str = "benchmark") -> dict[str, dict[str, tuple]]:
    """Per tracker: scores against the truth and against the altimeter."""
    folder = root / (f"d{depth}_a{altitude}_s{strength}_seed{seed}" + ("" if sea_state == SEA_STATE else f"_sea{sea_state:g}")
                     + ("" if sonar == "benchmark" else f"_{sonar}"))
    line, truth_file = folder / "lines" / "line_000.npz", folder / "truth" / "line_000.npz"
    if not (reuse and line.exists() and truth_file.exists()):
        survey = simulate_survey(case_settings(depth, altitude, strength, seed, sea_state, sonar), folder, seed)
        line, truth_file = survey.lines_npz[0], survey.truth[0]
    swath, truth = load_swath(line), load_truth(truth_file)
    true_altitude = truth["nadir_depth_m"] - swath.sensor_depth_m
    out = {}
    for method in TRACKER_METHODS:
        track = track_bottom(swath, TrackerSettings(method=method))
        tracked = track.altitude_m
        out[method] = {"truth": score(tracked - true_altitude), "altimeter": score(tracked - swath.altitude_m),
                       "altitude": float(np.median(true_altitude)), "bridged_z": bridged_z(track, true_altitude)}
    return out


BESIDE_PINGS = 50
"""How near a ping not picked a picked one is "beside" it, for the sigma summary (a bridged gap's length)."""


def bridged_z(track: BottomTrack, true_altitude: np.ndarray) -> dict[str, np.ndarray]:
    """Error over sigma at the pings the tracker bridged or held (``track.bridged``), and at the
    picked pings within :data:`BESIDE_PINGS` of one not picked (bridged, held or untracked)."""
    unpicked = track.bridged | np.isnan(track.altitude_m)
    z = (track.altitude_m - true_altitude) / track.sigma_m
    near = within_reach(unpicked, BESIDE_PINGS)
    return {"bridged": z[track.bridged & np.isfinite(z)], "beside": z[~unpicked & near & np.isfinite(z)]}


MEDIAN_TARGET_M = 0.15
OFF_TARGET = 0.01


def shallow_cases(strengths: tuple[float, ...], seed: int) -> list[tuple[float, float, float, int]]:
    """The shallow towed cases (sonar depth, altitude, strength, seed) at each of ``strengths``."""
    return [(d, a, s, seed) for s in strengths for d in SHALLOW_DEPTHS for a in SHALLOW_ALTITUDES]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=5)
    parser.add_argument("--shallow-seeds", default="", help="comma-separated seeds: the shallow towed cases again with each")
    parser.add_argument("--out", type=Path, default=None, help="also write the table here (markdown)")
    parser.add_argument("--quick", action="store_true", help="only the shallow cases at the main strength")
    parser.add_argument("--work", type=Path, default=None, help="keep the simulated lines here (default: a temporary folder)")
    parser.add_argument("--reuse", action="store_true", help="with --work: track the lines already there again")
    parser.add_argument("--sea-state", type=float, default=SEA_STATE, help="Douglas sea state of every case (the waves)")
    parser.add_argument("--sonar", default="benchmark", choices=sorted(SONARS),
                        help="the sonar and image formation of every case (SONARS in this module)")
    args = parser.parse_args()
    cases = [(d, a, MAIN_STRENGTH, args.seed) for d in DEPTHS for a in ALTITUDES]
    cases += shallow_cases(STRENGTHS, args.seed)
    if args.quick:
        cases = shallow_cases((MAIN_STRENGTH,), args.seed)
    extra = [int(s) for s in args.shallow_seeds.split(",") if s.strip()]
    cases += [case for seed in extra for case in shallow_cases((*STRENGTHS, MAIN_STRENGTH), seed)]
    started = time.perf_counter()
    lines = ["| seed | sonar depth (m) | altitude (m) | echo | tracker | tracked % | median abs. error (m) | off > 0.5 m % "
             "| vs altimeter: median (m) | off > 0.5 m % |", "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    shallow: dict[tuple[int, str, bool], list[tuple[float, float]]] = {}
    bridged: dict[tuple[str, str], list[np.ndarray]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        root = args.work or Path(tmp)
        for depth, altitude, strength, seed in cases:
            result = run_case(depth, altitude, strength, seed, root, args.reuse, args.sea_state, args.sonar)
            for method, r in result.items():
                tracked, median, off = r["truth"]
                _, median_alt, off_alt = r["altimeter"]
                lines.append(f"| {seed} | {depth:g} | {r['altitude']:.1f} | {strength:g} | {method} | {100 * tracked:.1f} | "
                             f"{median:.3f} | {100 * off:.1f} | {median_alt:.3f} | {100 * off_alt:.1f} |")
                for where, z in r["bridged_z"].items():
                    bridged.setdefault((method, where), []).append(z)
                if depth in SHALLOW_DEPTHS and altitude in SHALLOW_ALTITUDES and strength > 0:
                    shallow.setdefault((seed, method, depth > altitude), []).append((median, off))
            print(lines[-2], lines[-1], sep="\n", flush=True)
    minutes = (time.perf_counter() - started) / 60
    summary = ["", f"{len(cases)} cases in {minutes:.1f} min.", "",
               f"Shallow towed cases (sonar 1-3 m, altitude 2-6 m, with a surface echo): cases meeting a median of "
               f"{MEDIAN_TARGET_M} m and at most {100 * OFF_TARGET:g} % of pings off by more than 0.5 m, and the worst case:", ""]
    for (seed, method, after), values in sorted(shallow.items()):
        where = "surface echo after the seabed (sonar depth > altitude)" if after else "surface echo before or at the seabed"
        medians, offs = zip(*values)
        met = sum(m <= MEDIAN_TARGET_M and o <= OFF_TARGET for m, o in values)
        summary.append(f"- seed {seed}, {method}, {where}: {met} of {len(values)} cases; worst median {np.nanmax(medians):.3f} m, "
                       f"worst off > 0.5 m {100 * max(offs):.1f} %")
    summary += ["", "Error over the tracker's sigma (RMS 1 where the sigma is calibrated) at the pings it bridged or "
                f"held, and at the picked pings within {BESIDE_PINGS} pings of one not picked:", ""]
    for (method, where), values in sorted(bridged.items()):
        z = np.concatenate(values)
        rms, beyond = (np.sqrt(np.mean(z**2)), 100 * np.mean(np.abs(z) > 2)) if z.size else (np.nan, np.nan)
        stats = f"{z.size} pings; RMS {rms:.2f}, {beyond:.1f} % beyond 2 sigma" if z.size else "none"
        summary.append(f"- {method}, {where}: {stats}")
    print("\n".join(summary))
    if args.out:
        command = "python -m benchmarks.surface_echo" + (" --quick" if args.quick else "") + f" --seed {args.seed}"
        if extra:
            command += f" --shallow-seeds {','.join(map(str, extra))}"
        if args.sea_state != SEA_STATE:
            command += f" --sea-state {args.sea_state:g}"
        if args.sonar != "benchmark":
            command += f" --sonar {args.sonar}"
        args.out.write_text(f"# sparse.nadir with a sea-surface echo\n\n`{command}`\n\n" + "\n".join(lines + summary) + "\n")


if __name__ == "__main__":
    main()
