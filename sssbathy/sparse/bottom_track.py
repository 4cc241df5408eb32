"""Bottom tracking: the first seabed return in each ping of a sidescan waterfall.

Per ping and side (nadir-first samples), with ``method="ping"``:

1. intensities are log-compressed, the transmit ring-down (the leading run of saturated samples
   plus ``blanking_m``) is ignored, and the image is smoothed over a few pings and samples;
2. a step detector, the mean of the next ``persist_m`` of range minus the mean of the previous
   ``edge_m``, finds edges (the seabed stays bright once it starts, a fish or a ring-down tail
   does not); the first edge stronger than ``edge_fraction`` of the ping's
   strongest edge is taken (water-column targets and a wreck further out do not win: the
   first *strong* rise does), and located at its half-rise point between the water-column
   level before it and the seabed level after it;
With ``method="path"`` (the default) steps 1-2 are replaced by one path through all pings of a
side (:mod:`sssbathy.sparse.seabed_path`). Then, for both methods:

3. where the recorded sensor depth puts the sea-surface echo in front of the seabed and the
   tracker took it, the surface band is divided out and the side re-tracked
   (:mod:`sssbathy.sparse.surface_echo`; ``surface_echo=False`` turns this off);
4. the port and starboard picks are combined (their mean where both have one, but the one alone
   where the other lies far from the pings around it where they agree, :func:`combined_sides`;
   where one side failed, the other), then along track a running median
   rejects gross outliers (beyond 3 robust sigmas, 3 bins and 3 % of the range), a few picks left alone among
   dropped surface picks are removed, short gaps are interpolated (up to 4.5 s where most of the gap's surface
   picks were dropped; at the line's ends, pings whose surface picks were dropped, and those left out beside
   them, take the nearest pick) and a short running median smooths the result.

The pick is a slant range to the nearest seabed point in the (pitch-tilted) fan, so the altitude
is ``r cos(pitch)``. The uncertainty combines the bin size, the port/starboard disagreement, the
local scatter of the picks around the along-track median and, at a bridged or held ping, how far
the line's own picks depart from such a bridge (:func:`sssbathy.interpolation.bridging_departure_m`);
a tracked ping within ``max_gap_pings`` of an untracked one also carries its offset from the line
around it (:func:`sssbathy.interpolation.offsets_beside_gaps`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sssbathy.intensity import prefix_sums, running_statistic, true_runs
from sssbathy.interpolation import bridge_gaps, bridging_departure_m, offsets_beside_gaps
from sssbathy.sparse.seabed_path import (first_recorded, follow_first_return, range_smoothing_samples, ring_down_end,
                                         smoothed_log)
from sssbathy.sparse.surface_echo import (SurfaceFinding, follow_pings, longest_shared_run_pings,
                                         recorded_surface_range, reject_surface_echo_on_sides, tolerance_m,
                                         without_band_excursions_on_sides)
from sssbathy.swath import Swath


@dataclass(frozen=True)
class TrackerSettings:
    """Tuning of the bottom tracker (see the module docs)."""

    blanking_m: float = 0.5
    edge_m: float = 0.3
    persist_m: float = 1.0
    edge_fraction: float = 0.5
    ping_smoothing: int = 5
    # Where on the rise from water column to seabed the pick sits (0.5: half-rise; lower: nearer
    # the leading edge). A diagnostic knob (benchmarks/nadir_angle_checks.py), not a stage option.
    rise_fraction: float = 0.5
    median_pings: int = 15
    max_gap_pings: int = 50
    # Box smoothing across range: None (default) for three samples, or a length in metres (at
    # least three samples). A diagnostic knob (benchmarks/tracker_resolution.py), not a stage option.
    range_smoothing_m: float | None = None
    # "path" (default): one path through all pings (sssbathy.sparse.seabed_path), which holds on
    # weak nadir echoes; "ping": the first strong edge of each ping on its own (steps 1-2 of the
    # module docs), a few cm more precise on a clean echo but grossly off on a weak one
    # (docs/sparse.md). edge_m, edge_fraction and rise_fraction apply to "ping" only;
    # noise_sigmas, max_step_m and step_penalty to "path" only.
    method: str = "path"
    noise_sigmas: float = 1.0
    max_step_m: float = 0.25
    step_penalty: float = 0.5
    # Check the picks against the sea-surface echo where the sensor depth is known
    # (sssbathy.sparse.surface_echo); sonar_depth_m stands in for a file that records no depth.
    surface_echo: bool = True
    sonar_depth_m: float | None = None

    def __post_init__(self) -> None:
        if self.method not in TRACKER_METHODS:
            raise ValueError(f"bottom tracker method must be one of {', '.join(TRACKER_METHODS)}, not {self.method!r}")


TRACKER_METHODS = ("ping", "path")


@dataclass
class BottomTrack:
    """Altitude per ping from the first seabed return, with its uncertainty; NaN where none.

    ``bridged``: the pings whose altitude was bridged along track or held at a line's end, not
    picked (their sigma says how far such a bridge can be off, module docs)."""

    altitude_m: np.ndarray
    sigma_m: np.ndarray
    first_return_m: np.ndarray
    port_pick_m: np.ndarray
    starboard_pick_m: np.ndarray
    bridged: np.ndarray
    surface: dict[str, SurfaceFinding] = field(default_factory=dict)


def pick_side(image: np.ndarray, spacing_m: np.ndarray, settings: TrackerSettings,
              no_seabed_end: np.ndarray | None = None, earliest: np.ndarray | None = None) -> np.ndarray:
    """Slant range (m) of the first seabed return in each ping of one side; NaN where none.

    ``no_seabed_end``: per ping, the first sample that may be seabed, where that is known (the
    re-track behind a surface echo); the path tracker caps its threshold by what comes before it
    (:func:`sssbathy.sparse.seabed_path.boundary_scores`), the per-ping one needs no level.
    ``earliest``: per ping, the first sample the path tracker may pick (the re-track: the surface
    range). The per-ping tracker ignores it: its edge window reaches back before any such sample,
    and held to start there it lost the onset of a seabed 0.3 m behind the surface range
    (benchmarks/surface_echo.py, seed 20, 2 m / 2.3 m: 0.0 % of pings off became 6.7 %).
    """
    if settings.method == "path":
        return _pick_side_path(image, spacing_m, settings, no_seabed_end, earliest)
    return _pick_side_per_ping(image, spacing_m, settings)


def _pick_side_path(image: np.ndarray, spacing_m: np.ndarray, s: TrackerSettings,
                    no_seabed_end: np.ndarray | None = None, earliest: np.ndarray | None = None) -> np.ndarray:
    """The path tracker, run separately on each run of pings with the same sample spacing (a
    range change mid-line changes what one bin means, so a path in bins cannot cross it)."""
    picks = np.full(image.shape[0], np.nan)
    if image.shape[0] == 0:
        return picks
    change = np.flatnonzero(~np.isclose(spacing_m[1:], spacing_m[:-1], rtol=1e-6)) + 1
    for run in np.split(np.arange(image.shape[0]), change):
        picks[run] = follow_first_return(
            image[run], float(spacing_m[run[0]]), blanking_m=s.blanking_m, persist_m=s.persist_m,
            ping_smoothing=s.ping_smoothing, noise_sigmas=s.noise_sigmas,
            max_step_m=s.max_step_m, step_penalty=s.step_penalty, range_smoothing_m=s.range_smoothing_m,
            no_seabed_end=None if no_seabed_end is None else no_seabed_end[run],
            earliest=None if earliest is None else earliest[run])
    return picks


def _pick_side_per_ping(image: np.ndarray, spacing_m: np.ndarray, settings: TrackerSettings) -> np.ndarray:
    """The per-ping tracker: each ping's first strong edge, at its rise point (module docs, steps 1-2)."""
    n = image.shape[1]
    # Ring-down: the leading run of saturated (or top-valued) samples of each ping, plus blanking.
    ring = ring_down_end(image)
    recorded = first_recorded(image)
    spacing = float(np.median(spacing_m)) if spacing_m.size else 1.0
    smooth = smoothed_log(image, settings.ping_smoothing, range_smoothing_samples(spacing, settings.range_smoothing_m))
    picks = np.full(image.shape[0], np.nan)
    for k in range(image.shape[0]):
        dr = spacing_m[k]
        w = max(2, int(round(settings.edge_m / dr)))
        after = max(w, int(round(settings.persist_m / dr)))
        start = max(ring[k] + int(round(settings.blanking_m / dr)), recorded[k]) + w
        row = smooth[k]
        if start + after + w >= n:
            continue
        c = prefix_sums(row)
        i = np.arange(start, n - after)
        # The seabed stays bright once it starts: compare the next persist_m with the last edge_m,
        # so short bright blips (ring-down tails, fish) make weak edges.
        edge = (c[i + after] - c[i]) / after - (c[i] - c[i - w]) / w
        strongest = edge.max()
        if not strongest > 0:
            continue
        over = np.flatnonzero(edge >= settings.edge_fraction * strongest)
        # The first strong edge: run of samples over the threshold, take its peak.
        first = over[0]
        run_end = first
        while run_end + 1 < over.size + first and run_end + 1 - first < over.size and over[run_end + 1 - first] == run_end + 1:
            run_end += 1
        peak = first + int(np.argmax(edge[first : run_end + 1]))
        centre = int(i[peak])
        before = row[max(0, centre - 2 * w) : centre - w].mean() if centre - w > 0 else row[:centre].mean()
        after = row[centre + w // 2 : centre + 2 * w].max()
        half = before + settings.rise_fraction * (after - before)
        lo = max(start - w, centre - 2 * w)
        seg = row[lo : centre + w]
        above = np.flatnonzero(seg >= half)
        onset = lo + (above[0] if above.size else centre - lo)
        picks[k] = (onset + 0.5) * dr
    return picks


def _clean(picks: np.ndarray, spacing: np.ndarray, s: TrackerSettings) -> tuple[np.ndarray, np.ndarray]:
    """Reject picks far from the along-track running median; return cleaned picks and the local MAD."""
    median = running_statistic(picks, s.median_pings, np.nanmedian)
    residual = picks - median
    mad = running_statistic(np.abs(residual), s.median_pings * 3, np.nanmedian)
    # Only gross outliers are rejected: beyond 3 robust sigmas, and never within 3 range bins or
    # 3 % of the range (a running median lags a steep but real change, e.g. while diving).
    limit = np.maximum(3.0 * 1.4826 * mad, np.maximum(3.0 * spacing, 0.03 * np.abs(median)))
    good = np.isfinite(picks) & (np.abs(residual) <= limit)
    return np.where(good, picks, np.nan), 1.4826 * mad


def track_bottom(swath: Swath, settings: TrackerSettings | None = None, beam_edge_depression_deg: float = 90.0) -> BottomTrack:
    """Bottom-track both sides of ``swath`` and combine them along track (module docs).

    ``beam_edge_depression_deg`` is the depression angle (below horizontal, in the fan) at which
    the sonar's first seabed echo begins. 90 means the echo starts straight below the sonar, so
    the first return is at the altitude itself; sonars whose vertical beam does not reach nadir
    see the first echo where the inner edge of the beam meets the seabed, at
    ``altitude / sin(edge)``.
    """
    s = settings or TrackerSettings()
    spacing = swath.sample_spacing_m
    surface_m = surface_range_m(swath, s)
    images = {side: getattr(swath, side) for side in ("port", "starboard")}
    raw = {side: pick_side(image, spacing, s) for side, image in images.items()}
    surface: dict[str, SurfaceFinding] = {}
    dropped = np.zeros(swath.n_pings, dtype=bool)
    longest_band = s.max_gap_pings
    if s.surface_echo:
        def retrack(explained: np.ndarray, no_seabed_end: np.ndarray, earliest: np.ndarray | None) -> np.ndarray:
            return pick_side(explained, spacing, s, no_seabed_end, earliest)

        first_picks = raw
        # The per-ping tracker's edge window is as wide as edge_m: it cannot tell apart two echoes nearer than that.
        resolution = s.edge_m if s.method == "ping" else 0.0
        raw, surface = reject_surface_echo_on_sides(images, raw, surface_m, spacing, retrack, s.ping_smoothing, s.persist_m,
                                                    resolution, follow_pings(swath.time_s))
        longest_band = longest_shared_run_pings(swath.time_s, s.max_gap_pings)
        raw = without_band_excursions_on_sides(raw, surface_m, spacing, s.max_gap_pings, longest_band)
        # Pings whose surface pick a side dropped, with no seabed found beyond the band there.
        dropped = np.logical_or.reduce([np.isfinite(first_picks[side]) & np.isnan(raw[side]) for side in raw])
    port_raw, starboard_raw = raw["port"], raw["starboard"]
    port, port_mad = _clean(port_raw, spacing, s)
    starboard, starboard_mad = _clean(starboard_raw, spacing, s)
    combined, mad = _clean(combined_sides(port, starboard, spacing, s.median_pings), spacing, s)
    combined = _without_islands_among_dropped(combined, dropped, s.ping_smoothing, s.max_gap_pings,
                                              tolerance_m(float(np.median(spacing))))
    # Pings with a pick on either side that the along-track checks left out (_clean, the sides'
    # combination, the islands among dropped picks): at a line's end they can lie between the
    # band's dropped picks and the first tracked ping (benchmarks/surface_echo.py, sea state 5,
    # seed 31, 3 m / 4 m: 11 pings untracked at the line's start, 0 now).
    left_out = np.isnan(combined) & (np.isfinite(port_raw) | np.isfinite(starboard_raw))
    bridged = _bridge_dropped_gaps(bridge_gaps(combined, s.max_gap_pings), dropped, longest_band)
    filled = _hold_dropped_ends(bridged, dropped, s.max_gap_pings, left_out)
    first_return = np.where(np.isfinite(filled), running_statistic(filled, 5, np.nanmedian), np.nan)
    altitude = first_return * np.cos(np.radians(swath.pitch_deg)) * np.sin(np.radians(beam_edge_depression_deg))
    disagreement = np.abs(port - starboard) / 2.0
    # A tracked ping within a bridged gap's length of an untracked one can be a pick on its way into
    # the band whose picks were dropped (0.3-0.4 m short on sea state 5 test lines): as uncertain as
    # it lies off the line around it, over three times the longest bridge. A bridged or held ping is
    # as uncertain as the line's own picks show such a bridge to be, and carries its ends' offsets.
    beside = offsets_beside_gaps(combined, 3 * longest_band + 1, s.max_gap_pings)
    bridging = bridging_departure_m(combined, filled, beside)
    sigma = np.sqrt(spacing**2 + np.nan_to_num(disagreement) ** 2 + np.nan_to_num(mad) ** 2
                    + np.nan_to_num(bridging) ** 2 + np.nan_to_num(beside) ** 2)
    sigma = np.where(np.isfinite(altitude), sigma, np.nan)
    bridged_pings = np.isfinite(altitude) & np.isnan(combined)
    return BottomTrack(altitude, sigma, first_return, port_raw, starboard_raw, bridged_pings, surface)


ASTRAY = 3.0
"""How many times the sides' agreement limit a side's pick must lie from the agreeing pings around
it to be left out of the combination (:func:`combined_sides`)."""


def combined_sides(port: np.ndarray, starboard: np.ndarray, spacing_m: np.ndarray, median_pings: int) -> np.ndarray:
    """One first-return range per ping from both sides' cleaned picks.

    Where both sides have a pick, their mean: the first return is the same nadir seabed seen from
    both sides, and across a slope the mean of the two nearest points is nearer the nadir than
    either. Where one side lies within the agreement limit (3 bins, 0.3 m and 3 % of the range) of
    the running median of the agreeing pings around it (over ``3 * median_pings``; where none
    agree there, the nearest such median up to ``3 * median_pings`` further) and the other more
    than :data:`ASTRAY` times that from it, the other is astray (a short excursion into a surface
    band or the water column) and the first stands alone. Where one side failed, the
    other. Taking the nearer of the two whenever they disagree by more than 0.3 m, or the one
    nearer the agreeing pings, made more pings worse than better (docs/lab.md).
    """
    both = np.isfinite(port) & np.isfinite(starboard)
    mean = 0.5 * (port + starboard)
    limit = np.maximum(np.maximum(3.0 * spacing_m, 0.3), 0.03 * np.abs(mean))
    agree = both & (np.abs(port - starboard) <= limit)
    reach = 3 * median_pings
    reference = _nearest_within(running_statistic(np.where(agree, mean, np.nan), reach, np.nanmedian), reach)
    with np.errstate(invalid="ignore"):
        port_off, starboard_off = np.abs(port - reference), np.abs(starboard - reference)
    # Astray: three times as far from the agreeing pings as the sides may differ (a ridge or a
    # boulder on one side moves its first return less than that, and the mean stays).
    port_only = (port_off <= limit) & (starboard_off > ASTRAY * limit)
    starboard_only = (starboard_off <= limit) & (port_off > ASTRAY * limit)
    resolved = np.where(port_only, port, np.where(starboard_only, starboard, mean))
    return np.where(both, resolved, np.fmin(port, starboard))


def _nearest_within(values: np.ndarray, reach: int) -> np.ndarray:
    """``values`` with each NaN replaced by the nearest finite value at most ``reach`` pings away
    (the earlier one on a tie); NaN where there is none."""
    finite = np.flatnonzero(np.isfinite(values))
    if finite.size == 0:
        return values.copy()
    pings = np.arange(values.size)
    after = np.minimum(np.searchsorted(finite, pings), finite.size - 1)
    before = np.maximum(after - 1, 0)
    nearest = np.where(np.abs(finite[before] - pings) <= np.abs(finite[after] - pings), finite[before], finite[after])
    near = np.abs(nearest - pings) <= reach
    return np.where(np.isfinite(values), values, np.where(near, values[nearest], np.nan))


def _without_islands_among_dropped(values: np.ndarray, dropped: np.ndarray, longest: int, max_gap: int,
                                   tolerance: float) -> np.ndarray:
    """``values`` with each run of at most ``longest`` tracked pings between untracked ones removed
    where the untracked pings just before or after it include pings whose surface picks were
    dropped, the line through the tracked pings on either side misses the run by more than
    ``tolerance``, and the gap left is at most ``max_gap`` pings (so it is bridged).

    Where the line decided for the surface band, a few picks left standing among the band's
    dropped ones can be the band's too, or strays in the water column between it and the seabed
    (a wave crest's band moves faster than a side's surface range follows it): alone in the gap,
    nothing around them outvotes them, and the gap is bridged through them
    (benchmarks/surface_echo.py, sea state 5, seed 14, 3 m / 6.1 m: three pings 2.1-2.6 m short
    took 19 pings of the bridge with them). Picks on the seabed there lie on the bridge, and stand.
    """
    out = values.copy()
    runs = true_runs(np.isfinite(values))
    # The first and last runs have no gap on one side.
    for before, run, after in zip(runs, runs[1:], runs[2:]):
        left, right = int(before[-1]), int(after[0])  # the tracked pings either side
        if run.size > longest or right - left - 1 > max_gap:
            continue
        if not (dropped[left + 1:run[0]].any() or dropped[run[-1] + 1:right].any()):
            continue
        bridge = np.interp(run, [left, right], [values[left], values[right]])
        if np.all(np.abs(values[run] - bridge) > tolerance):
            out[run] = np.nan
    return out


MIN_DROPPED_SHARE = 0.5
"""The share of a gap's pings whose surface picks were dropped for it to be bridged up to the longest
shared run (:func:`_bridge_dropped_gaps`): most of such a gap is the band's, the rest its edges,
which the along-track checks leave out on the picks' way to the seabed."""


def _bridge_dropped_gaps(values: np.ndarray, dropped: np.ndarray, longest: int) -> np.ndarray:
    """``values`` with each gap inside the line of at most ``longest`` pings bridged linearly where
    at least :data:`MIN_DROPPED_SHARE` of its pings had their surface picks dropped: a trough or
    crest that both sides heard the band through for longer than a bridged gap (step 6 of
    :mod:`sssbathy.sparse.surface_echo`, :data:`~sssbathy.sparse.surface_echo.MAX_SHARED_RUN_S`)."""
    out = values.copy()
    runs = true_runs(np.isfinite(values))
    for before, after in zip(runs, runs[1:]):
        left, right = int(before[-1]), int(after[0])
        gap = np.arange(left + 1, right)
        if gap.size <= longest and dropped[gap].mean() >= MIN_DROPPED_SHARE:
            out[gap] = np.interp(gap, [left, right], [values[left], values[right]])
    return out


def _hold_dropped_ends(values: np.ndarray, dropped: np.ndarray, max_gap: int,
                       left_out: np.ndarray | None = None) -> np.ndarray:
    """At either end of the line, a run of at most ``max_gap`` untracked pings whose surface picks
    were dropped takes the nearest tracked value.

    Inside the line such pings are bridged from both sides (:func:`bridge_gaps`); at an end there
    is one side only. The seabed is there (the line decided that their first picks were the
    surface band, steps 5-6 of :mod:`sssbathy.sparse.surface_echo`) and as continuous as inside, so
    the nearest pick stands in for it, as far as a gap would be bridged. ``left_out``: pings whose
    picks the along-track checks left out; they may be part of such a run (between the band's
    dropped picks and the first tracked ping, where the picks move from the band to the seabed),
    as long as some of its pings were dropped. A run with a ping that had no pick at all is left
    untracked.
    """
    out = values.copy()
    finite = np.flatnonzero(np.isfinite(out))
    if finite.size == 0:
        return out
    claimed = dropped if left_out is None else dropped | left_out
    head, tail = int(finite[0]), int(finite[-1]) + 1
    if 0 < head <= max_gap and claimed[:head].all() and dropped[:head].any():
        out[:head] = out[head]
    if 0 < out.size - tail <= max_gap and claimed[tail:].all() and dropped[tail:].any():
        out[tail:] = out[tail - 1]
    return out


def surface_range_m(swath: Swath, settings: TrackerSettings) -> np.ndarray:
    """Slant range of the nearest sea-surface point per ping: the sonar's depth (NaN where unknown).

    The recorded sensor depth, or ``settings.sonar_depth_m`` where it is given; a depth of 0 is
    what files without a depth sensor record, so it counts as unknown.
    """
    if settings.sonar_depth_m is not None:
        return np.full(swath.n_pings, float(settings.sonar_depth_m))
    return recorded_surface_range(swath.sensor_depth_m, swath.n_pings)
