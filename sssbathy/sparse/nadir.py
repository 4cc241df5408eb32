"""``sparse.nadir``: bottom tracking of the first seabed return in the sidescan itself."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Literal

import numpy as np

from sssbathy.intensity import true_runs
from sssbathy.options import option
from sssbathy.products import Soundings
from sssbathy.sparse.base import SparseOptions, SparseSourceBase, nadir_soundings
from sssbathy.sparse.bottom_track import BottomTrack, TrackerSettings, track_bottom
from sssbathy.swath import Swath

log = logging.getLogger(__name__)


class NadirOptions(SparseOptions):
    tracker: Literal["path", "ping"] = option(
        "path",
        description="'path' (default): the first return followed from ping to ping as one path, robust to a weak "
        "echo under the track; 'ping': each ping's first strong edge on its own (the earlier tracker, a few cm more "
        "precise on a clean echo, grossly off on a weak one); calibrate beam_edge_depression_deg with the same tracker",
    )
    beam_edge_depression_deg: float = option(
        90.0,
        description="depression angle at which the sonar's first seabed echo begins (90: straight down); "
        "sonars whose vertical beam does not reach nadir need their own value",
        unit="deg", gt=10, le=90,
    )
    blanking_m: float = option(0.5, description="range after the transmit ring-down that is never picked", unit="m", ge=0)
    edge_m: float = option(0.3, description="tracker 'ping': range before a candidate edge compared with what follows", unit="m", gt=0)
    persist_m: float = option(1.0, description="range after a candidate edge that must stay bright", unit="m", gt=0)
    edge_fraction: float = option(0.5, description="tracker 'ping': an edge counts if at least this share of the ping's strongest", gt=0, le=1)
    noise_sigmas: float = option(1.0, description="tracker 'path': the seabed threshold, in robust spreads of the dark "
                                 "class (water column, shadows) above its median", gt=0)
    max_step_m: float = option(0.25, description="tracker 'path': the most the first return may move from one ping to the next",
                               unit="m", gt=0)
    surface_echo: bool = option(
        True, description="where the recorded sensor depth (or sonar_depth_m) puts the sea-surface echo in front of the "
        "seabed and the tracker took it, divide the surface band out and track again (docs/sparse.md)")
    sonar_depth_m: float | None = option(
        None, description="sonar depth below the surface, for files that record none (hull-mounted sonars often record 0): "
        "where the surface echo starts", unit="m", gt=0)
    median_pings: int = option(15, description="along-track running-median window for outlier rejection (an even count "
                               "takes one ping more, to stay centred)", unit="pings", ge=3)
    max_gap_pings: int = option(50, description="interpolate gaps in the track up to this long", unit="pings", ge=0)


class NadirSource(SparseSourceBase):
    """Altitude from the first seabed return on both sidescan channels (no altimeter needed).

    Where the line also has a recorded altitude, the agreement (median absolute difference,
    correlation) is logged, so a surveyor sees at once whether the two instruments agree.
    """

    name = "sparse.nadir"
    Options = NadirOptions
    options: NadirOptions

    def measure(self, swath: Swath) -> Soundings:
        o = self.options
        settings = TrackerSettings(method=o.tracker, blanking_m=o.blanking_m, edge_m=o.edge_m, persist_m=o.persist_m,
                                   edge_fraction=o.edge_fraction, noise_sigmas=o.noise_sigmas,
                                   max_step_m=o.max_step_m, median_pings=o.median_pings, max_gap_pings=o.max_gap_pings,
                                   surface_echo=o.surface_echo, sonar_depth_m=o.sonar_depth_m)
        track = track_bottom(swath, settings, o.beam_edge_depression_deg)
        for side, finding in track.surface.items():
            (log.warning if finding.rejected else log.info)("%s: %s: %s: %s", self.name, swath.source, side, finding.describe())
        log.info("%s: %s: %s", self.name, swath.source, describe_track(track))
        agreement = compare_with_recorded(track.altitude_m, swath.altitude_m)
        if agreement:
            log.info("%s: %s: bottom track vs recorded altitude over %d pings: median |diff| %.3f m, bias %.3f m, correlation %.4f",
                     self.name, swath.source, agreement["pings"], agreement["median_abs_m"], agreement["bias_m"], agreement["correlation"])
        return nadir_soundings(swath, track.altitude_m, track.sigma_m, self.name)


def describe_track(track: BottomTrack) -> str:
    """One line on how much of a line the track holds: pings tracked, how many of them bridged or
    held (and the longest such run), and the sigma's median and largest value."""
    tracked = np.isfinite(track.altitude_m)
    if not tracked.any():
        return f"no ping tracked of {tracked.size}"
    runs = true_runs(track.bridged)
    longest = max((run.size for run in runs), default=0)
    return (f"{int(tracked.sum())} of {tracked.size} pings tracked, {int(track.bridged.sum())} of them bridged or "
            f"held (longest run {longest} pings); sigma median {np.nanmedian(track.sigma_m):.3f} m, "
            f"largest {np.nanmax(track.sigma_m):.3f} m")


def compare_with_recorded(tracked: np.ndarray, recorded: np.ndarray) -> dict[str, float] | None:
    """Median absolute difference, median bias and correlation where both exist (None if < 10 pings)."""
    both = np.isfinite(tracked) & np.isfinite(recorded)
    if both.sum() < 10:
        return None
    diff = tracked[both] - recorded[both]
    return {
        "pings": int(both.sum()),
        "median_abs_m": float(np.median(np.abs(diff))),
        "bias_m": float(np.median(diff)),
        "correlation": float(np.corrcoef(tracked[both], recorded[both])[0, 1]),
    }


def nadir_report(xtf: Path, figure: Path, settings: TrackerSettings | None = None) -> dict[str, object]:
    """Bottom-track a real XTF line and compare with its recorded altitude (docs/sparse.md figure).

    Reports the geometric default (first echo straight below, 90 deg) and a two-fold
    cross-calibrated beam edge: the edge angle estimated on one half of the pings is applied to
    the other half, so no ping is judged with a value fitted to its own recorded altitude.
    ``settings``: the tracker's (default: ``TrackerSettings()``).
    """
    from sssbathy.plots import plot_altitude_series
    from sssbathy.sparse.calibration import edge_from_ratio
    from sssbathy.formats import read_swath

    swath = read_swath(xtf)
    recorded = swath.altitude_m
    geometric = track_bottom(swath, settings)
    report: dict[str, object] = {"file": xtf.name, "pings": swath.n_pings,
                                 "geometric (90 deg)": compare_with_recorded(geometric.altitude_m, recorded)}
    halves = [np.arange(swath.n_pings) < swath.n_pings // 2, np.arange(swath.n_pings) >= swath.n_pings // 2]
    cross = np.full(swath.n_pings, np.nan)
    edges = []
    for fit, apply in ((halves[0], halves[1]), (halves[1], halves[0])):
        ratio = np.nanmedian(recorded[fit] / geometric.altitude_m[fit])
        edges.append(edge_from_ratio(ratio))
        cross[apply] = geometric.altitude_m[apply] * ratio
    report["beam edge from each half (deg)"] = [round(e, 2) for e in edges]
    report["cross-calibrated"] = compare_with_recorded(cross, recorded)
    plot_altitude_series(swath.time_s, {"recorded altitude": recorded, "sparse.nadir (90 deg)": geometric.altitude_m,
                                        "sparse.nadir (cross-calibrated edge)": cross}, figure,
                         f"{xtf.name}: bottom track from the sidescan vs recorded altitude")
    return report
