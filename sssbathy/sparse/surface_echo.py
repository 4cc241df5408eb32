"""The sea-surface echo in front of the seabed: found from the recorded sensor depth, explained, re-tracked.

A sidescan at depth ``d`` hears the sea surface from slant range ``d`` on (the nearest surface
point is straight above, whatever the attitude): a band of moderate echo and reverberation that
fades with range. Where the sonar is shallower than its altitude this band comes *before* the
seabed, and a first-return tracker takes its start for the seabed. Where the sonar is deeper
than its altitude the band lies on top of the seabed echo, after the first return, and does not
matter.

Both trackers are therefore run twice at most, per side and surface range:

1. as usual; the pings whose first return lies within ``surface_window_m`` (0.5 m) of the
   surface range are *at the surface*. The surface range is the recorded sensor depth; the waves
   shift the band's start by metres at sea state 4, so where a range that follows the first picks
   along track (:func:`followed_surfaces`; not where it lies before the recorded depth over the
   line, on the seabed of a sonar deeper than its altitude) differs from it, the line is read at
   both (steps 1-5),
   and the reading at the followed range stands where it takes in more first picks at the surface
   and finds the seabed behind the band in more pings, or in nearly as many while leaving fewer
   picks at the band (:func:`reject_surface_echo_on_sides`). Fewer than ``MIN_AT_SURFACE`` at-surface
   pings, or fewer than ``MIN_AT_SURFACE_SHARE`` of both sides' pings over the line: nothing is
   changed (the surface echo, if any, comes after the seabed or is too weak to be picked; a few
   picks there are the tracker's strays in the water column, which a band, being in every ping,
   is not).
2. The surface band is measured where it was picked: per block of ``BLOCK_PINGS`` pings, the
   median over the at-surface pings of the intensity at ``u`` samples after each ping's surface
   range, less that ping's water level. The surface echo only fades once it has started, so the
   profile is made non-increasing after its peak (a running minimum): where the seabed's rise
   lifts the median again (to twice the running minimum, or above ``SEABED_HELD`` times it for a
   surface window; from where it began to stay above ``SEABED_LIFT`` times it for a surface
   window), the band's fade is continued from there as the power of range fitted between its
   peak and there, rather than held at its level at the seabed's onset. This needs no model of
   the surface and no cut: the seabed, brighter than the band, survives it. The band's peak is
   looked for only up to ``BAND_PEAK_M`` after where its at-surface pings' first returns lie: a
   seabed a few decimetres behind the surface range (a sonar about as deep as its altitude) is
   brighter than the band, and taken for its peak it would be divided out. Where the range
   followed the waves, the pings at a trough (the range more than :func:`tolerance_m` before the
   recorded depth) have their band measured on their own where there are enough of them: the
   other at-surface pings can be the seabed's own first picks at the recorded depth.
3. Every sample is divided by ``(water + band) / water``: the band becomes water-column level,
   a seabed echo brighter than the band stays above it. The tracker runs again on that image,
   told that up to the surface range plus :func:`tolerance_m` there is no seabed in the
   pings whose first pick lies from the surface window on (the path tracker's threshold comes
   from those samples: :func:`sssbathy.sparse.seabed_path.no_seabed_threshold`); at a range that
   followed the waves, the path tracker may pick nothing before it in those pings and the ones the
   first pass left empty.
4. A ping whose first pick lies from the surface window on (or that has none) takes the new pick
   where it is a seabed beyond the band: further out than both the surface range and the first
   pick by at least :func:`separation_m` (by the edge window for the per-ping tracker), further
   from the surface range than the first pick (of two echoes in one ping, the one nearer the
   surface range is the band's onset), brighter just after it than the band just before it (the
   far half of the stretch between the two picks, clear of the band's bright onset, which can be
   as bright as the seabed), not brighter there than the near half at the followed range, and at
   the recorded depth where the first pick lies more than :func:`tolerance_m` behind it and the
   new pick within ``persist_m`` of it (the first pick starts an echo that fades, the band, not
   one still rising to its peak: a range that followed the first picks, or a first pick behind
   the recorded depth, may lie on the seabed's own onset, which the division dims so that the
   re-track finds it again a little further in), and, over as long a stretch as the band
   lasted, on average at least ``MIN_SEABED_RISE`` times as bright as that band (where the first
   pick starts an echo that fades by ``BAND_FADE``, as it is or with the band divided out: the
   band's tail before a seabed no brighter than the band's onset can be half the seabed's level)
   and brighter than the far half of the stretch between the two picks, with the ping going on
   for at least half that stretch beyond it. The last tests are what a seabed *at* the surface
   range fails: with its echo divided out, the re-track finds only the dim far range, where a
   patch can rise above a shadow but does not stay brighter than the seabed's own echo before
   it, or lies in the ping's last metres.
5. The line decides, on both sides' evidence: where the new picks replace at least
   ``MIN_REPICKED_SHARE`` of the first picks in the surface window over the line (not counting
   those at the seabed the new picks find nearby, below), and at least
   ``MIN_NEARBY_SHARE`` over the ``DECISION_PINGS`` pings around a ping, the band is the band in
   the other pings there too, and their surface picks are dropped and bridged along track from
   their neighbours. Otherwise every first pick stands: where the seabed lies at the surface
   range, hardly any ping finds a seabed beyond it. The decision is local because a seabed with
   relief can lie before the surface range in one stretch of a line and behind it in the next.
   Where the line decides for the band, a surface pick within :func:`separation_m` of the seabed
   the new picks find nearby (their running median over ``DECISION_PINGS`` pings, both sides) is
   that seabed, lying at the surface range, and stands; so does one within :func:`tolerance_m` of
   it and beyond the other side's surface pick in the same ping by :func:`separation_m` (the nearer
   of the two is the band's onset, brought nearer than the recorded depth by a wave trough).
   A first pick in the same ping as another side's dropped surface pick, within the surface window
   of it and more than :func:`tolerance_m` before that seabed, is the band too, and is dropped: a
   side can pick a wave crest's band in too few pings for its own range to follow it there.
   Before the line decides, a new pick more than ``ASTRAY_REPICK`` tolerances beyond the lower
   quartile of the new picks nearby is no seabed behind the band but one beyond a shadow: a ridge
   or a boulder at nadir, its echo divided out with the band, shadows the seabed behind it, and
   the re-track finds the seabed after the shadow. It is not taken, its surface pick is rejected,
   and it counts for the band nowhere.

6. Once the line has decided, a side's short excursions into the band are dropped and bridged
   along track (:func:`without_band_excursions`): a run of picks, no longer than a bridgeable gap,
   more than ``EXCURSION_M`` before the seabed along the line and reaching the band's range. A wave
   crest brings the band before a seabed well behind the surface range for a second or so, in too
   few pings for the follower (step 1) and outside the recorded depth's window; a trough brings it
   before the seabed of a sonar deeper than its altitude, in both sides at the same range. A run
   that both sides share may last up to ``MAX_SHARED_RUN_S`` (the slow troughs and crests of a
   high sea), and is bridged that far. A pick beside the other side's dropped excursion, and off
   its own seabed, is the band too (:func:`without_picks_beside_excursions`).

Ping-to-ping continuity comes from the path tracker's dynamic programme (it runs on the whole
line), and the port/starboard combination keeps the sides' agreement; both see the same surface
at the same range, so the surface cannot be told apart by that alone, only by where the file
says it must be and by the seabed's rise above it.
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass
from typing import Callable

import numpy as np

from sssbathy.intensity import centred_windows, prefix_sums, running_mean, running_statistic, true_runs
from sssbathy.sparse.seabed_path import first_recorded, persist_bins, ring_down_end

Retrack = Callable[[np.ndarray, np.ndarray, np.ndarray | None], np.ndarray]
"""The tracker run again on the band-divided image: (image, first sample per ping that may be
seabed, first sample per ping that the path tracker may pick or None) -> slant range per ping."""

BLOCK_PINGS = 64
MIN_AT_SURFACE = 10
# A surface echo that fools the tracker does so in a stretch of pings (the band is in every ping);
# first returns at the surface range in fewer than this share of both sides' pings are strays (noise
# picks in the water column of a sonar near the surface), and the line is left as it is
# (benchmarks/surface_echo.py: at least 5.6 % where the re-track found the seabed behind a band;
# benchmarks/first_return_check.py: at most 1.9 % on lines with no surface echo, sonar 0.5 m deep).
MIN_AT_SURFACE_SHARE = 0.03
MIN_REPICKED_SHARE = 0.2
# The stretch of a line (pings, centred on a ping) whose share of re-picks decides for the band there (step 5).
DECISION_PINGS = 128
# Over those pings, re-picks in at least this share of the at-surface first picks decide for the band
# there: behind a bright band the seabed is found in few pings, where the seabed lies before the
# surface range in none (benchmarks/surface_echo.py: at least 16 % along seed 5's 3 m / 4 m line at
# strength 1, at most 3 % where seed 7's 2 m / 1.9 m line has the seabed before the surface range).
MIN_NEARBY_SHARE = 0.05
# How far after the first return the band's peak may lie in the at-surface pings' median (its onset
# blurred by the waves and by the range smoothing).
BAND_PEAK_M = 0.15
# The seabed's onset beyond the band: the next persist_m at least this many times as bright as the persist_m before it.
MIN_SEABED_RISE = 2.0
# Or, where the first pick starts an echo that fades (its near half at least BAND_FADE times as
# bright as its far half), as much brighter in the image with the band divided out: the band's
# tail can lie close to the seabed's level where the seabed starts just behind the band
# (benchmarks/surface_echo.py, seed 10, 3 m / 3.9 m: over the line's first pings the seabed lies
# 0.6 m behind the band and rises above its tail by less than twice; 6.1 % of pings off without
# this, 0.0 % with it).
BAND_FADE = 1.5
# Where the seabed lifts the band's profile (step 2): from the first sample before the profile
# reaches twice its running minimum from which it stays above this many times that minimum for a
# surface window (benchmarks/surface_echo.py, 10 m / 20 m: 26.2 % of pings off with the fade
# continued only from where the profile reached twice its minimum, 0.0 % from where the lift began,
# both before SEABED_HELD; 0.6 % with it).
SEABED_LIFT = 1.25
# A seabed is there where the profile rises to twice its running minimum, or stays above this many
# times it for a surface window: a band brighter than the seabed leaves a tail that the seabed
# lifts by less than twice along parts of a line (benchmarks/surface_echo.py, seed 5, 5 m / 6 m:
# 100 % of pings off with twice only, 2.1 % with this).
SEABED_HELD = 1.5
# The surface range follows the waves (:func:`followed_surfaces`): this many steps of at most one
# surface window each, never further than MAX_WAVE_M from the recorded depth (about three times the
# RMS of sea state 5's waves, 0.8 m: at two and a half times, the crests' band lay beyond that
# reach, and benchmarks/surface_echo.py's per-ping tracker had 1.6-3.4 % of pings off on 1-3 m over
# 6.1 m at sea state 5, seed 14, against 0.0 % at three), from the running median over FOLLOW_S
# seconds of pings (FOLLOW_PINGS where the ping times are unknown, at least MIN_FOLLOW_PINGS) of the
# first picks there, where at least MIN_FOLLOWED_SHARE of those pings have one. Sea state 4's 6.8 s
# waves move the surface at 0.6 m/s RMS: over longer windows the median lags the crests
# (benchmarks/surface_echo.py, sea state 4: 64 pings, 2.8 s, left up to 31.8 % of pings off).
WAVE_STEPS = 3
MAX_WAVE_M = 2.5
MIN_FOLLOWED_SHARE = 0.25
FOLLOW_S = 0.4
FOLLOW_PINGS = 9
MIN_FOLLOW_PINGS = 5
# Where no first picks lie within the surface window of the recorded depth, the band is looked for
# a window further out at a time, and taken there only where it is what was picked along at least
# this share of the line (the band is in every ping; a seabed that comes near the surface range
# for a stretch is not the surface: 43 of the Iver2 line's pings, seabed 12 m below a sonar
# 14 m deep).
MIN_FAR_SEEDED_SHARE = 0.5
# The reading at the followed range stands where it leaves fewer picks at the band only while it
# re-tracks at least this share of the pings the recorded reading did (reject_surface_echo_on_sides;
# benchmarks/surface_echo.py: 0.72-0.95 where it was the better reading at sea state 4, 0 where
# the range had followed a seabed 1 m behind the recorded depth, seed 8's 1 m / 2 m at sea state 2;
# 0.50 where port's range had followed its seabed 0.95 m behind the band in stretches and the
# reading left the line's last 47 pings on the band, --sonar speckled-40m, sea state 3, seed 45,
# 1 m / 2 m: 9.0 % of pings off at 0.5, 0.0 % at 0.6. Over 387 shallow cases the followed reading
# stood in 105, and 0.53 was the only other share below 0.72: the same 0.0 % either way).
MIN_MOVED_REPICKS = 0.6
# A new pick this many tolerances beyond the lower quartile of the new picks nearby (both sides,
# DECISION_PINGS) lies beyond a shadow, not behind the band (step 5). The lower quartile rather
# than the median: the first return is the nearest seabed, and where one side's re-track lies beyond
# a ridge's shadow for a stretch, those re-picks can be most of the new picks there
# (benchmarks/surface_echo.py, seed 6, 2 m / 2.3 m: starboard 3.7 m against 2.2 m in pings 730-742).
# Three tolerances, as combined_sides calls a side astray: a seabed sloping under the track moves
# less than that from the quartile over the window.
ASTRAY_REPICK = 3.0


@dataclass(frozen=True)
class SurfaceFinding:
    """What the surface-echo check found on one side of a line (logged by ``sparse.nadir``)."""

    expected_m: tuple[float, float] | None
    at_surface: int
    pings: int
    repicked: int
    dropped: int = 0
    # First returns at the surface range in too few of the line's pings (both sides) to be a band.
    strays: bool = False
    # How far the surface range followed the waves from the recorded depth (least, most), where it moved.
    waves_m: tuple[float, float] | None = None

    @property
    def rejected(self) -> bool:
        """Whether picks at the surface echo were replaced by a seabed further out."""
        return self.repicked > 0

    def describe(self) -> str:
        """One line for the log."""
        if self.expected_m is None:
            return "no sensor depth recorded: surface echo not checked"
        lo, hi = self.expected_m
        where = f"surface echo expected at {lo:.2f}-{hi:.2f} m"
        if self.waves_m is not None:
            where += f" ({self.waves_m[0]:+.2f} to {self.waves_m[1]:+.2f} m with the waves)"
        if self.at_surface < MIN_AT_SURFACE:
            return f"{where}; not where the seabed was picked ({self.at_surface} of {self.pings} pings)"
        if self.strays:
            return (f"{where}; first return there in {self.at_surface} of {self.pings} pings, kept: too few on the line "
                    f"for a band (under {MIN_AT_SURFACE_SHARE:.0%} of both sides' pings), stray picks")
        if not self.rejected:
            return (f"{where}; first return there in {self.at_surface} of {self.pings} pings, kept: "
                    "no seabed rise beyond it (seabed at the surface range, or no brighter echo)")
        return (f"{where}; first return there in {self.at_surface} of {self.pings} pings, rejected as the surface: "
                f"seabed re-tracked beyond it in {self.repicked}, {self.dropped} left to the along-track interpolation")


def surface_window_m(spacing_m: float) -> float:
    """How near the recorded surface range the surface echo may start: 3 bins, at least 0.5 m.

    The surface moves with the waves relative to the sonar (a swell moves it for many pings at a
    time), and the recorded depth has its own error and offset from the transducer.
    """
    return max(3.0 * spacing_m, 0.5)


def tolerance_m(spacing_m: float) -> float:
    """How far apart two readings of the seabed (or a seabed and the surface range) may lie and
    still count as the same: 3 bins, at least 0.3 m."""
    return max(3.0 * spacing_m, 0.3)


def separation_m(spacing_m: float) -> float:
    """How far beyond a first pick a second echo in the same ping must start to be told apart from
    it: 3 bins, at least 0.1 m. Less than :func:`tolerance_m`, which allows for the waves and the
    recorded depth's error between pings: within one ping a seabed 0.1-0.3 m behind the band's
    onset is resolved."""
    return max(3.0 * spacing_m, 0.1)


def surface_profile(smooth: np.ndarray, water: np.ndarray, start: np.ndarray, rows: np.ndarray, onset_bins: int,
                    peak_end: int | None = None) -> np.ndarray:
    """Band level (linear, above water) at ``u = -onset_bins ...`` samples from the surface range, non-increasing after its peak.

    ``peak_end``: the profile index before which the peak lies (module docs, step 2); by default
    the end of the onset window.
    """
    n = smooth.shape[1]
    length = n - int(start[rows].min()) + onset_bins
    u = np.arange(length) - onset_bins
    index = start[rows, None] + u[None, :]
    inside = (index >= 0) & (index < n)
    values = np.where(inside, smooth[rows[:, None], np.clip(index, 0, n - 1)] - water[rows, None], np.nan)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # an offset no at-surface ping reaches: all-NaN column
        profile = np.nanmedian(values, axis=0)
    profile = np.nan_to_num(profile, nan=0.0)
    # The echo starts within the onset window (waves, depth error); after its peak it only fades.
    end = 2 * onset_bins + 1 if peak_end is None else int(np.clip(peak_end, 1, 2 * onset_bins + 1))
    peak = int(np.argmax(profile[:end]))
    fading = profile.copy()
    fading[peak:] = np.minimum.accumulate(profile[peak:])
    first_range_bins = float(np.median(start[rows])) + 0.5 - onset_bins
    return np.maximum(_extrapolate_fading(profile, fading, peak, first_range_bins, onset_bins), 0.0)


def _extrapolate_fading(profile: np.ndarray, fading: np.ndarray, peak: int, first_range_bins: float,
                        lift_bins: int) -> np.ndarray:
    """Beyond where the seabed lifts the profile, continue the band's fade as the power of range
    fitted to it between its peak and there, instead of holding its last level (which would dim the
    seabed behind it as much as the band). A seabed is there where the profile rises to twice the
    fading level, or stays above ``SEABED_HELD`` times it for ``lift_bins`` samples; it lifts the
    profile from where that rise began: the first sample before it from which the profile stays
    above ``SEABED_LIFT`` times the fading level for ``lift_bins`` samples (a seabed's echo grows
    over its first decimetres, and a sustained lift, unlike one sample's, is no fluctuation of the
    median). ``first_range_bins``: the range, in bins, of profile index 0."""
    tail, level = profile[peak + 1 :], fading[peak + 1 :]
    known = level > 0
    risen = (tail > 2.0 * level) & known
    lifted = np.zeros(0, dtype=np.int64)
    if 1 <= lift_bins <= tail.size:
        # The least of the profile over the lift_bins samples from each index on.
        ahead = np.lib.stride_tricks.sliding_window_view(tail, lift_bins).min(axis=1)
        ratio = np.divide(ahead, level[: ahead.size], out=np.zeros(ahead.size), where=known[: ahead.size])
        risen[: ahead.size] |= ratio > SEABED_HELD
        lifted = np.flatnonzero(ratio > SEABED_LIFT)
    rise = np.flatnonzero(risen)
    if rise.size == 0:
        return fading
    start = int(rise[0])
    lifted = lifted[lifted <= start]
    seabed = peak + 1 + (int(lifted[0]) if lifted.size else start)
    band = np.arange(peak + 1, seabed)
    band = band[fading[band] > 0]
    if band.size < 5:
        return fading
    r = first_range_bins + np.arange(profile.size, dtype=np.float64)
    slope, intercept = np.polyfit(np.log(r[band]), np.log(fading[band]), 1)
    if not slope < 0:
        return fading
    out = fading.copy()
    tail = np.arange(seabed, profile.size)
    out[tail] = np.minimum(fading[tail], np.exp(intercept) * r[tail] ** slope)
    return out


def explain_surface(image: np.ndarray, ping_smoothed: np.ndarray, at_surface: np.ndarray, surface_bins: np.ndarray,
                    onset_bins: int, first_bins: np.ndarray, peak_bins: int,
                    troughs: np.ndarray | None = None) -> np.ndarray:
    """The image with the surface band divided out (module docs, steps 2-3); float64.

    ``ping_smoothed``: the image as float64, running-mean smoothed over the tracker's pings;
    ``first_bins``: each ping's first pick, in bins; ``peak_bins``: how far after the at-surface
    pings' median first pick the band's peak may lie; ``troughs``: the pings whose surface range
    lies before the recorded depth by more than :func:`tolerance_m` (a wave trough over the
    sonar), whose band is measured on their own where a block and its neighbours hold at least
    ``MIN_AT_SURFACE`` of them at the surface.
    """
    pings, n = image.shape
    data = image.astype(np.float64)
    smooth = running_mean(ping_smoothed, 3, axis=1)
    first = np.maximum(ring_down_end(image), first_recorded(image))
    # Water level: the median before the surface echo (where the first pick said water is).
    water = np.full(pings, np.nan)
    for k in np.flatnonzero(at_surface):
        lo, hi = int(first[k]), int(surface_bins[k]) - onset_bins
        if hi - lo >= 3:
            water[k] = np.median(smooth[k, lo:hi])
    fallback = np.nanmedian(water) if np.isfinite(water).any() else 0.0
    # The trackers work on log1p of the intensities, where one unit (one count of integer samples)
    # is the quietest water that still shows: a water level of 0 (no noise recorded, or near-range
    # blanking) divided out would drown the seabed behind the band with it.
    floor = 1.0
    water = np.maximum(np.where(np.isfinite(water), water, fallback), floor)
    out = data.copy()
    everywhere = np.flatnonzero(at_surface)

    def peak_end(rows: np.ndarray) -> int:
        return onset_bins + int(np.median(first_bins[rows] - surface_bins[rows])) + peak_bins + 1

    line_profile = None
    for block in range(0, pings, BLOCK_PINGS):
        rows = np.arange(block, min(block + BLOCK_PINGS, pings))
        # Measured on the at-surface pings of this block and its neighbours; where they are too
        # few, on the whole line's (the surface is there in every ping, picked or not).
        near = everywhere[(everywhere >= block - BLOCK_PINGS) & (everywhere < block + 2 * BLOCK_PINGS)]
        if near.size >= 3:
            profile = surface_profile(smooth, water, surface_bins, near, onset_bins, peak_end(near))
        else:
            if line_profile is None:
                some = everywhere[:: max(1, everywhere.size // 512)]
                line_profile = surface_profile(smooth, water, surface_bins, some, onset_bins, peak_end(some))
            profile = line_profile
        profiles = [(rows, profile)]
        if troughs is not None and np.count_nonzero(troughs[near]) >= MIN_AT_SURFACE:
            # Where a trough brings the band nearer than the recorded depth, it is measured on the
            # troughs' pings alone: elsewhere the at-surface pings can be the seabed's own first
            # picks at the recorded depth, whose profile would dim the seabed behind the trough's band.
            dips = near[troughs[near]]
            dip_profile = surface_profile(smooth, water, surface_bins, dips, onset_bins, peak_end(dips))
            profiles = [(rows[~troughs[rows]], profile), (rows[troughs[rows]], dip_profile)]
        for some_rows, some_profile in profiles:
            u = np.arange(some_profile.size) - onset_bins
            for k in some_rows:
                index = surface_bins[k] + u
                keep = (index >= 0) & (index < n)
                out[k, index[keep]] *= water[k] / (water[k] + some_profile[keep])
    return out


@dataclass(frozen=True)
class _SideReading:
    """One side's first picks, its re-track beyond the band, and which pings it replaces or would drop."""

    picks: np.ndarray
    again: np.ndarray
    take: np.ndarray
    rejected: np.ndarray
    finding: SurfaceFinding

    @classmethod
    def unchanged(cls, picks: np.ndarray, finding: SurfaceFinding) -> _SideReading:
        nothing = np.zeros(picks.size, dtype=bool)
        return cls(picks, picks, nothing, nothing, finding)

    def resolved(self, band: np.ndarray) -> tuple[np.ndarray, SurfaceFinding]:
        """The picks and the finding once the line has decided, per ping, whether the band is the band."""
        if not band.any():
            return self.picks, dataclasses.replace(self.finding, repicked=0, dropped=0)
        rejected = self.rejected & band
        out = np.where(self.take, self.again, self.picks)
        out = np.where(rejected, np.nan, out)
        return out, dataclasses.replace(self.finding, dropped=int(rejected.sum()))


def reject_surface_echo(image: np.ndarray, picks: np.ndarray, surface_m: np.ndarray | None, spacing_m: np.ndarray,
                        pick: Retrack, ping_smoothing: int, persist_m: float,
                        at_surface: np.ndarray, resolution_m: float = 0.0, strays: bool = False,
                        followed_m: np.ndarray | None = None) -> _SideReading:
    """One side read for the surface echo (module docs, steps 1-4); the line decides (step 5).

    ``surface_m``: the recorded sensor depth per ping (None or non-positive where unknown);
    ``pick``: the tracker, run again (:data:`Retrack`);
    ``at_surface``: the pings whose first pick lies at the surface range (:func:`surface_picks`);
    ``resolution_m``: how far apart two echoes in one ping must start for the tracker to tell them
    apart, where that is more than :func:`separation_m` (the per-ping tracker's edge window);
    ``strays``: the line's first returns at the surface range are too few for a band (step 1), and
    the side is left as it is; ``followed_m``: the surface range following the waves
    (:func:`followed_surfaces`; by default the recorded depth), where the band is looked for and
    the first pick must start an echo that fades (step 4: where the range followed the first picks,
    it may lie on the seabed's own onset).
    """
    pings = picks.size
    recorded = recorded_surface_range(surface_m, pings)
    known = np.isfinite(recorded)
    if not known.any():
        return _SideReading.unchanged(picks, SurfaceFinding(None, 0, pings, 0))
    expected = (float(np.min(recorded[known])), float(np.max(recorded[known])))
    spacing = float(np.median(spacing_m))
    tolerance = tolerance_m(spacing)
    window = surface_window_m(spacing)
    surface = recorded if followed_m is None else np.where(known, followed_m, np.nan)
    waves = surface - recorded
    moved = (float(np.nanmin(waves)), float(np.nanmax(waves))) if np.nanmax(np.abs(waves)) > window else None
    count = int(at_surface.sum())
    if count < MIN_AT_SURFACE or strays:
        finding = SurfaceFinding(expected, count, pings, 0, strays=strays and count >= MIN_AT_SURFACE, waves_m=moved)
        return _SideReading.unchanged(picks, finding)
    surface_bins = _bins(np.nan_to_num(surface, nan=0.0), spacing_m)
    onset = max(1, int(np.ceil(window / spacing)))
    ping_smoothed = running_mean(image.astype(np.float64), ping_smoothing, axis=0)
    # Any first pick from the surface range on may be the band (the echo starts within the waves of
    # the recorded depth, and a pick can land inside the band), and so may a ping the first pass
    # left empty: the re-track, which no longer sees the band, decides where it finds a seabed that
    # rises above the band.
    candidate = known & (np.isnan(picks) | (picks >= surface - window))
    # Where such a first pick was made, what comes before it is water and the band, and the seabed
    # lies beyond the surface range plus the tolerance in most of them: up to there the re-track
    # sees no seabed, and its threshold is set from it (not where the seabed came first).
    beyond_band = np.where(candidate & np.isfinite(picks), surface_bins + int(np.ceil(tolerance / spacing)), 0)
    first_bin = _bins(picks, spacing_m)
    peak_bins = int(np.ceil(max(3.0 * spacing, BAND_PEAK_M) / spacing))
    troughs = (surface < surface_m - tolerance) if followed_m is not None else None
    explained = explain_surface(image, ping_smoothed, at_surface, surface_bins, onset, first_bin, peak_bins, troughs)
    # At a range that followed the waves, the path tracker's re-track looks for no seabed before
    # that range in those pings: a new pick there is no seabed beyond the band (step 4), and where
    # a ping's band starts before the range followed there (which only interpolates where the band
    # was not picked), its undivided onset held the re-track's path in the band for the pings
    # around it (seed 14, sonar 2 m over 6 m, sea state 4: 22 pings of a crest's band left
    # standing). Not at the recorded depth: there the re-track then found the onset of a seabed
    # lying at the surface range just behind it, and decided a stretch for the band (tests: seed
    # 14, 2 m over 1.8-2.1 m, blanking to 1.2 m: 5.2 % of pings off, 0.0 % without).
    again = pick(explained, beyond_band, None if followed_m is None else np.where(candidate, surface_bins, 0))
    # The seabed rises above the band where it starts: compare the original image after and before the new pick.
    level = _WindowMeans(np.log1p(ping_smoothed))
    persist = persist_bins(persist_m, spacing)
    new_bin = _bins(again, spacing_m)  # picks lie inside the ping
    after = level.after(new_bin, persist)
    middle = (first_bin + new_bin + 1) // 2
    # The seabed rises above the band just before it (valley: the far half of the stretch between
    # the two picks, at most persist_m, clear of the band's bright onset, which can be as bright as
    # the seabed), and stays above it for as long as the band lasted: beyond a seabed at the
    # surface range, the re-track finds only the dim far range, where a patch that rises above a
    # shadow passes the first test but not the second.
    stays, valley = _beyond_and_before(level, first_bin, new_bin, middle, persist)
    # Nor is a seabed behind the band dimmer than what lies between the band and it: over the far
    # half of that stretch there is water or the band's fading tail, where a seabed at the surface
    # range, divided out with the band, leaves its own echo, brighter than the far range beyond.
    stretch = level.mean(np.minimum(middle, new_bin - 1), new_bin)
    # At a range that followed the first picks, which may lie on the seabed's own onset, the first
    # pick starts an echo that fades (the band) rather than one still rising to its peak (which the
    # band's division dims and a re-track then finds further in): the near half of the stretch is
    # at least as bright as its far half. Asked at the recorded depth only where the first pick lies
    # more than the tolerance behind it and the new pick within persist_m of it: there the first
    # pick is the seabed's own onset, found again a little further in (seed 6, 2 m / 2.3 m, strength
    # 0.2: 14.3 % of pings off without this test, 0.0 % with it), where first picks in the water
    # column of a sonar near the surface, its noise, lie metres before the seabed and their two
    # halves differ by chance (benchmarks/nadir_noise.py at noise 0.4, per-ping tracker: asked of
    # them all, 95 % 1.4-1.5 m instead of 0.28 m).
    band_onset = level.mean(first_bin, np.maximum(middle, first_bin + 1))
    own_onset = (picks > surface + tolerance) & (again - picks <= persist_m)
    # And the ping must go on long enough beyond the new pick to show that it stays (at least half
    # the band's length): the last metres of a ping are no evidence of a seabed.
    room = (image.shape[1] - new_bin) >= np.maximum(persist, (new_bin - first_bin) // 2)
    # Of two echoes in one ping, the one nearer the surface range is the band's onset: where the
    # seabed comes first, the band's onset behind it is no seabed further out.
    separation = max(separation_m(spacing), resolution_m)
    seabed = (np.isfinite(again) & (again > np.fmax(surface, picks) + separation) & (after > valley)
              & _rises(stays - valley, band_onset - stretch, explained, ping_smoothing, first_bin, new_bin, middle,
                       persist)
              & (stays > stretch) & room
              & ((band_onset >= stretch) | ((followed_m is None) & ~own_onset))
              & ~(np.abs(picks - surface) >= again - surface))
    take = candidate & seabed
    # A surface pick that the re-track did not replace: dropped if the line decides for the band (step 5).
    rejected = candidate & ~take & (np.abs(picks - surface) <= window)
    return _SideReading(picks, again, take, rejected, SurfaceFinding(expected, count, pings, int(take.sum()), waves_m=moved))


def _beyond_and_before(means: _WindowMeans, first_bin: np.ndarray, new_bin: np.ndarray, middle: np.ndarray,
                       persist: int) -> tuple[np.ndarray, np.ndarray]:
    """Per ping, the mean from the new pick on over as long a stretch as the band lasted (at least
    ``persist`` samples), and the mean over the far half of the stretch between the two picks, from
    ``middle`` (at most ``persist`` samples before the new pick: the band just before the seabed,
    clear of its bright onset, which can be as bright as the seabed)."""
    before = means.mean(np.minimum(np.maximum(new_bin - persist, middle), new_bin - 1), new_bin)
    return means.after(new_bin, np.maximum(persist, new_bin - first_bin)), before


def _rises(recorded_rise: np.ndarray, band_fade: np.ndarray, explained: np.ndarray, ping_smoothing: int,
           first_bin: np.ndarray, new_bin: np.ndarray, middle: np.ndarray, persist: int) -> np.ndarray:
    """Per ping, whether the image rises by ``MIN_SEABED_RISE`` at the new pick (module docs, step 4).

    ``recorded_rise``: the rise (log) in the image as recorded (:func:`_beyond_and_before`). Where
    the first pick starts an echo that fades (``band_fade``, the log ratio of the near half of the
    stretch between the picks to its far half, at least ``BAND_FADE``), the band's own tail lies
    before the new pick, and the rise may instead be found in ``explained``, the image with the band
    divided out, smoothed over ``ping_smoothing`` pings as the recorded one is.
    """
    threshold = np.log(MIN_SEABED_RISE)
    rises = recorded_rise > threshold
    fades = band_fade > np.log(BAND_FADE)
    if not (fades & ~rises).any():
        return rises
    divided = _WindowMeans(np.log1p(np.maximum(running_mean(explained, ping_smoothing, axis=0), 0.0)))
    beyond, before = _beyond_and_before(divided, first_bin, new_bin, middle, persist)
    return rises | (fades & (beyond - before > threshold))


def reject_surface_echo_on_sides(images: dict[str, np.ndarray], picks: dict[str, np.ndarray], surface_m: np.ndarray | None,
                                 spacing_m: np.ndarray, pick: Retrack, ping_smoothing: int,
                                 persist_m: float, resolution_m: float = 0.0, window_pings: int = FOLLOW_PINGS
                                 ) -> tuple[dict[str, np.ndarray], dict[str, SurfaceFinding]]:
    """Both sides' picks with the surface echo rejected, decided for the line (module docs, step 5).

    Both sides hear the same surface at the same range, so the decision uses the evidence of both:
    the new picks stand only where, over the line, they replace at least ``MIN_REPICKED_SHARE`` of
    the first picks in the surface window, and the surface picks that were not replaced are
    dropped only where the new picks do so over the ``DECISION_PINGS`` pings around them, and not
    where they lie at the seabed the new picks find nearby. Where the seabed lies at the surface
    range, hardly any ping finds a seabed beyond it, and every first pick stands. The line is read
    at the recorded depth and, where the waves moved it, at :func:`followed_surfaces`' range too
    (module docs, step 1), followed over ``window_pings`` pings (:func:`follow_pings`).
    """
    args = (images, picks, surface_m, spacing_m, pick, ping_smoothing, persist_m, resolution_m)
    recorded = _line_read(*args, None)
    surface = recorded_surface_range(surface_m, next(iter(picks.values())).size)
    known = np.isfinite(surface)
    if not known.any():
        return recorded[:2]
    followed = followed_surfaces(picks, surface_m, spacing_m, window_pings)
    if not any(np.any(followed[side][known] != surface[known]) for side in followed):
        return recorded[:2]
    # Where the waves moved the range, the line is read at both, and the reading at the moved range
    # stands where it takes in more first picks at the surface and finds the seabed behind the band
    # in more pings, or in at least MIN_MOVED_REPICKS of as many while leaving fewer of its picks at
    # the band (within the surface window of the moved range). At the band's own range the re-track
    # explains it in most pings; at a range the water column's noise led (a sonar near the surface,
    # first picks early in the water), or a seabed within MAX_WAVE_M of the recorded depth, it finds
    # no seabed behind and re-picks next to nothing; where the recorded depth's window held the
    # band's picks already, the moved range adds nothing to them, and the recorded depth stands
    # (seed 10, 3 m / 3.9 m, sea state 2, the simulator's slow waves at 7b83509: the same 1712 first
    # picks at both, and the moved reading left 14 pings of the band at the line's start). Re-picks
    # alone kept the recorded reading where the path tracker's picks at wave crests lay outside its
    # window and stayed there: the recorded reading re-picked a few more pings elsewhere.
    moved = _line_read(*args, followed)
    window = surface_window_m(float(np.median(spacing_m)))

    def at_band(reading: tuple) -> int:
        return sum(int(np.sum(np.abs(reading[0][side] - followed[side]) <= window)) for side in followed)

    explains = moved[2] > recorded[2] or (moved[2] >= MIN_MOVED_REPICKS * recorded[2]
                                          and at_band(moved) < at_band(recorded))
    return moved[:2] if moved[3] > recorded[3] and explains else recorded[:2]


def _line_read(images: dict[str, np.ndarray], picks: dict[str, np.ndarray], surface_m: np.ndarray | None,
               spacing_m: np.ndarray, pick: Retrack, ping_smoothing: int,
               persist_m: float, resolution_m: float,
               followed: dict[str, np.ndarray] | None
               ) -> tuple[dict[str, np.ndarray], dict[str, SurfaceFinding], int, int]:
    """Both sides read at the surface range ``followed`` (None: the recorded depth) and decided for
    the line (:func:`reject_surface_echo_on_sides`), how many first picks the new ones replaced, and
    how many first picks lay at the surface range."""
    ranges = followed if followed is not None else {side: surface_m for side in images}
    at_surface = {side: surface_picks(picks[side], ranges[side], spacing_m) for side in images}
    strays = sum(int(m.sum()) for m in at_surface.values()) < MIN_AT_SURFACE_SHARE * sum(p.size for p in picks.values())
    readings = {side: reject_surface_echo(images[side], picks[side], surface_m, spacing_m, pick, ping_smoothing, persist_m,
                                          at_surface[side], resolution_m, strays,
                                          None if followed is None else followed[side]) for side in images}
    spacing = float(np.median(spacing_m))
    # Re-picks beyond a shadow are no evidence of the band: left out before the line decides (where
    # they decided a stretch, the band's picks there were dropped with none re-tracked beside them,
    # a gap longer than is bridged: seed 6, 2 m / 2.3 m, strength 1, 6.0 % of pings off).
    readings = _without_repicks_beyond_a_shadow(readings, at_surface, spacing)
    taken = sum(int(r.take.sum()) for r in readings.values())
    band = np.zeros(next(iter(picks.values())).size, dtype=bool)  # per ping: whether the band was picked there
    # Over the line, surface picks at the seabed the new picks find nearby are that seabed, no
    # evidence against the band: where the seabed lies at the recorded depth and the troughs'
    # band comes before it, they outnumber the troughs' re-picks (seed 5, 2 m / 2 m, sea state 4,
    # per-ping tracker: 18.2 % of pings off). In the share around each ping they still count: left
    # out there too, seed 6's 2 m / 2.3 m at strength 0.2 lost 62 pings (its seabed's own onset,
    # re-found a little further in, lies more than a separation from the new picks, is no pick at
    # the seabed by that test, and the stretch was decided for the band).
    # The seabed the new picks find nearby, for both rules below (keeping a pick there changes no new pick).
    nearby = _seabed_nearby(readings) if taken > 0 else None
    kept = _kept_at_the_seabed(readings, at_surface, spacing, resolution_m, nearby) if taken > 0 else readings
    rejected = sum(int(r.rejected.sum()) for r in kept.values())
    if taken > 0 and taken >= MIN_REPICKED_SHARE * (taken + rejected):
        window = np.ones(DECISION_PINGS)
        taken_near = np.convolve(sum(r.take.astype(np.float64) for r in readings.values()), window, mode="same")
        rejected_near = np.convolve(sum(r.rejected.astype(np.float64) for r in readings.values()), window, mode="same")
        band = (taken_near > 0) & (taken_near >= MIN_NEARBY_SHARE * (taken_near + rejected_near))
        readings = _dropped_beside_the_other_sides_band(kept, band, spacing, nearby)
    out, findings = {}, {}
    for side, reading in readings.items():
        out[side], findings[side] = reading.resolved(band)
    return out, findings, sum(f.repicked for f in findings.values()), sum(int(m.sum()) for m in at_surface.values())


EXCURSION_M = 0.5
# How far before the seabed along the line (its running median over EXCURSION_MEDIAN_GAPS times the
# longest run step 6 drops) a run of picks must come to be an excursion into the band
# (without_band_excursions): less than a wave crest's band can lie before the seabed. At sea
# states 4-5 the crests bring the band of a sonar 2 m deep to 0.5-0.9 m before a seabed 4 m
# down (benchmarks/surface_echo.py, sea state 4, seed 14, 2 m / 4.1 m: 1.8 % of pings off at 1 m,
# 0.0 % at 0.5 m; at sea state 5 three more cases). A boulder higher than this whose top lies within
# the band's reach for no longer than a bridged gap is bridged over: an error of its height there,
# as large as the band's pick would have been.
EXCURSION_MEDIAN_GAPS = 3
MIN_COHERENT_SHARE = 0.5
# That running median is the seabed only where at least this share of the picks over it lie
# within EXCURSION_M of it: the per-ping tracker's picks can scatter over the far range, and their
# median with them (benchmarks/surface_echo.py, seed 8, 2 m / 1.7 m: without this, picks of the
# seabed at 1.7 m were dropped, 4.3 % of pings off became 24.4 %).
MIN_SHARED_TROUGH = 0.5
# A run before the recorded depth (a trough's band before a seabed near or before the surface
# range) is an excursion only where at least this share of its picks more than EXCURSION_M
# before the seabed lie within tolerance_m of the other side's pick in the same ping: the surface
# is as near to both sides, a boulder beside the track is not. On a test line with ten times the
# simulator's boulders (tests/sparse/test_surface_echo.py's _towed_line, 3 m / 2 m, seed 5,
# boulders_per_ha=300) a run on one side only took the path tracker from 1.3 to 2.5 % of pings
# off; 1.3 % with this share.


MAX_SHARED_RUN_S = 4.5
# A run that both sides share (at least MIN_SHARED_TROUGH of its picks more than EXCURSION_M before
# the seabed within tolerance_m of the other side's pick) is dropped while it lasts up to this
# long, beyond the longest bridged gap, and its gap bridged (bottom_track.track_bottom): half the
# peak period of sea state 5's waves (9 s, sssbathy.sim.surface), as long as a trough or crest can
# hold the band before the seabed. On test lines 3 m over 2.4 m at sea state 5
# (tests/sparse/test_surface_echo.py's _towed_line, seeds 1-5) troughs held it for 60-80 pings
# (2.7-3.6 s): with 50 pings 4 of 5 lines missed the targets with either tracker; with this, 2
# with the path tracker (a one-sided band at the line's start) and none with the per-ping one. A
# boulder beside the track is heard on one side only; one under it, whose top both sides see at
# the same range, is bridged over with such a run.


def longest_shared_run_pings(time_s: np.ndarray | None, max_gap_pings: int) -> int:
    """The longest shared run :func:`without_band_excursions` drops: ``MAX_SHARED_RUN_S`` at the
    line's median ping interval, never shorter than ``max_gap_pings`` (which it is where the ping
    times are unknown or not increasing)."""
    interval = median_ping_interval_s(time_s)
    if interval is None:
        return max_gap_pings
    return max(max_gap_pings, int(round(MAX_SHARED_RUN_S / interval)))


def seabed_along_line(picks: np.ndarray, longest_run_pings: int) -> np.ndarray:
    """One side's seabed along the line for step 6: its picks' running median over
    ``EXCURSION_MEDIAN_GAPS * longest_run_pings + 1`` pings (``longest_run_pings``: the longest run
    step 6 drops), so that a run is never most of the picks it is judged against."""
    return running_statistic(picks, EXCURSION_MEDIAN_GAPS * longest_run_pings + 1, np.nanmedian)


def without_band_excursions_on_sides(picks: dict[str, np.ndarray], surface_m: np.ndarray | None,
                                     spacing_m: np.ndarray, max_gap_pings: int,
                                     longest_shared_pings: int | None = None) -> dict[str, np.ndarray]:
    """Step 6 on the two sides of a line: each side without its excursions
    (:func:`without_band_excursions`, with the other side's picks), then without its picks beside
    the other side's dropped ones (:func:`without_picks_beside_excursions`). Each side's seabed
    along the line is taken once, for both."""
    (first, first_picks), (second, second_picks) = picks.items()
    longest = max(max_gap_pings, longest_shared_pings or 0)
    seabeds = {side: seabed_along_line(p, longest) for side, p in picks.items()}
    after = {first: without_band_excursions(first_picks, surface_m, spacing_m, max_gap_pings, second_picks,
                                            seabeds[first], longest_shared_pings),
             second: without_band_excursions(second_picks, surface_m, spacing_m, max_gap_pings, first_picks,
                                             seabeds[second], longest_shared_pings)}
    return without_picks_beside_excursions(picks, after, spacing_m, seabeds)


def without_band_excursions(picks: np.ndarray, surface_m: np.ndarray | None, spacing_m: np.ndarray,
                            max_gap_pings: int, other_side: np.ndarray | None = None,
                            seabed: np.ndarray | None = None, longest_shared_pings: int | None = None) -> np.ndarray:
    """One side's picks without its short excursions into the band, NaN there (bridged along track later).

    A wave crest can bring the band's onset before a seabed that lies well behind the surface
    range for a second or so, in both sides, while the band is picked nowhere else: the follower
    (:func:`followed_surfaces`) finds too few picks to follow it there and the line is read at the
    recorded depth, outside whose window the crest's band lies. Such a run is an excursion: the
    picks come more than ``EXCURSION_M`` before the seabed along the line (their running median,
    :func:`seabed_along_line`), at least one of them within the band's reach (from the surface
    window before the recorded depth to ``MAX_WAVE_M`` beyond it), the run is no longer than
    ``max_gap_pings`` and the seabed around it lies more than ``EXCURSION_M`` beyond the
    surface window, where at least ``MIN_COHERENT_SHARE`` of the picks around lie within
    ``EXCURSION_M`` of that seabed. The picks between its first and last that lie more than
    :func:`tolerance_m` before the seabed belong to it: the band can come nearer the seabed at a
    crest than on its way there and back.

    A trough brings the band before the seabed of a sonar deeper than its altitude, or less than the
    surface window shallower, in both sides at the same range. Such a run is an excursion where at
    least ``MIN_SHARED_TROUGH`` of its picks more than ``EXCURSION_M`` before the seabed lie up to
    ``MAX_WAVE_M`` before the recorded depth (within the surface window too: over a seabed just
    behind the surface range, a trough's band lies there) and within :func:`tolerance_m` of
    ``other_side``'s pick in the same ping, and the seabed around it is coherent as above, wherever
    it lies. It runs from the first to the last such shared pick more than :func:`tolerance_m`
    before the seabed: the band's picks draw the running median towards them. Without ``other_side``
    no run counts as a trough's. ``seabed``: that running median, where the caller has it already.

    Either run may be longer than ``max_gap_pings``, up to ``longest_shared_pings``
    (:func:`longest_shared_run_pings`), where at least ``MIN_SHARED_TROUGH`` of its picks more than
    ``EXCURSION_M`` before the seabed lie within :func:`tolerance_m` of ``other_side``'s: a trough
    or crest of a slow sea can hold the band for longer than a gap is bridged, in both sides.

    A seabed does not rise to the surface range and fall back within a bridgeable gap; a boulder
    higher than ``EXCURSION_M`` whose top lies in the band's reach does, and is bridged over with it
    (where both sides see its top at the same range, at a trough too).
    """
    surface = recorded_surface_range(surface_m, picks.size)
    if not np.isfinite(surface).any():
        return picks
    spacing = float(np.median(spacing_m))
    window = surface_window_m(spacing)
    longest = max(max_gap_pings, longest_shared_pings or 0)
    width = EXCURSION_MEDIAN_GAPS * longest + 1
    seabed = seabed_along_line(picks, longest) if seabed is None else seabed
    with np.errstate(invalid="ignore"):
        near_seabed = np.where(np.isfinite(picks), np.abs(picks - seabed) <= EXCURSION_M, np.nan)
        coherent = running_statistic(near_seabed, width, np.nanmean) >= MIN_COHERENT_SHARE
        before = picks < seabed - EXCURSION_M
        off_seabed = picks < seabed - tolerance_m(spacing)
        in_reach = before & (picks >= surface - window) & (picks <= surface + MAX_WAVE_M)
        shared = (np.abs(picks - other_side) <= tolerance_m(spacing) if other_side is not None
                  else np.zeros(picks.size, dtype=bool))
        at_trough = off_seabed & shared & (picks >= surface - MAX_WAVE_M) & (picks < surface)
        clear = (seabed > surface + window + EXCURSION_M) & coherent
    out = picks.copy()
    # Pings without a pick among the excursion's are part of it (the tracker rejects some on its way),
    # and so are those still off the seabed between its far picks (benchmarks/surface_echo.py, sea
    # state 5, seed 23, 2 m / 3.8 m: the band 0.5-0.7 m before the seabed on its way, 0.50 m at its
    # crest; 1.3 % of pings off when the run ended at the crest's picks, 0.0 % now).
    for stretch in true_runs(off_seabed | np.isnan(picks)):
        marked = stretch[before[stretch]]
        if marked.size == 0:
            continue
        run = np.arange(marked[0], marked[-1] + 1)
        if in_reach[run].any() and np.all(clear[marked]):
            pass  # a crest's band
        elif at_trough[marked].mean() >= MIN_SHARED_TROUGH and np.all(coherent[marked]):
            shared_band = stretch[at_trough[stretch]]
            run = np.arange(min(marked[0], shared_band[0]), max(marked[-1], shared_band[-1]) + 1)
        else:
            continue
        # A run longer than a bridged gap must be shared: most of its marked picks (each more than
        # EXCURSION_M before the seabed) within the tolerance of the other side's.
        if run.size <= max_gap_pings or (run.size <= longest and shared[marked].mean() >= MIN_SHARED_TROUGH):
            out[run] = np.nan
    return out


def without_picks_beside_excursions(before: dict[str, np.ndarray], after: dict[str, np.ndarray],
                                    spacing_m: np.ndarray, seabeds: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Each side's picks after :func:`without_band_excursions` (``after``; ``before``: its input),
    NaN also where, in the same ping, the other side's pick was dropped as an excursion and this
    one lies within :func:`tolerance_m` of it and more than that before this side's seabed along
    the line (``seabeds``: :func:`seabed_along_line` of each side's ``before`` picks, as
    :func:`without_band_excursions` judged them against).

    Both sides hear the band at the same range, but one side's run can come less than
    ``EXCURSION_M`` before its seabed while the other's reaches further and is dropped: the first
    then stands alone there (benchmarks/surface_echo.py, sea state 5, seed 46, 1 m / 3.7 m: port's
    picks 0.41-0.50 m before its seabed beside starboard's dropped crest, 1.1 % of pings off).
    """
    tolerance = tolerance_m(float(np.median(spacing_m)))
    out = {}
    for side, picks in after.items():
        seabed = seabeds[side]
        kept = picks.copy()
        for other in after:
            if other == side:
                continue
            dropped = np.where(np.isfinite(before[other]) & np.isnan(after[other]), before[other], np.nan)
            with np.errstate(invalid="ignore"):
                beside = (np.abs(picks - dropped) <= tolerance) & (picks < seabed - tolerance)
            kept[beside] = np.nan
        out[side] = kept
    return out


def recorded_surface_range(surface_m: np.ndarray | None, pings: int) -> np.ndarray:
    """The surface range per ping from the recorded sensor depth: NaN where it is not recorded (missing or
    not positive)."""
    if surface_m is None:
        return np.full(pings, np.nan)
    recorded = np.asarray(surface_m, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        return np.where(np.isfinite(recorded) & (recorded > 0), recorded, np.nan)


def median_ping_interval_s(time_s: np.ndarray | None) -> float | None:
    """The line's median interval between increasing, finite ping times; None where there is none."""
    times = np.asarray(time_s if time_s is not None else [], dtype=np.float64)
    steps = np.diff(times) if times.size > 1 else np.zeros(0)
    steps = steps[np.isfinite(steps) & (steps > 0)]
    return float(np.median(steps)) if steps.size else None


def follow_pings(time_s: np.ndarray | None) -> int:
    """How many pings :func:`followed_surfaces` takes its running median over: ``FOLLOW_S`` seconds
    at the line's median ping interval, at least ``MIN_FOLLOW_PINGS``, odd; ``FOLLOW_PINGS`` where the
    ping times are unknown or not increasing."""
    interval = median_ping_interval_s(time_s)
    if interval is None:
        return FOLLOW_PINGS
    count = max(MIN_FOLLOW_PINGS, int(round(FOLLOW_S / interval)))
    return count + 1 - count % 2


def followed_surfaces(picks: dict[str, np.ndarray], surface_m: np.ndarray | None,
                      spacing_m: np.ndarray, window_pings: int = FOLLOW_PINGS) -> dict[str, np.ndarray]:
    """Each side's surface range per ping, following the waves from the recorded depth (NaN where unknown).

    The waves move the surface up to metres from where the recorded depth puts it, rising and
    falling every few seconds: at sea state 4 the band starts up to 1.8 m away at the crests,
    outside any window that also keeps a seabed a metre behind the surface range apart from it. So
    the range is followed, one :func:`surface_window_m` at a time: over ``window_pings`` pings
    around each ping (:func:`follow_pings`: a fraction of a wave period), the median of the first
    picks within that window of the range so far, where at least ``MIN_FOLLOWED_SHARE`` of those
    pings have one, interpolated along track between (the band is in every ping, the seabed's
    picks break it); ``WAVE_STEPS`` steps, never beyond ``MAX_WAVE_M`` of the recorded depth.
    Where no first picks lie within the window of the recorded depth, the first step looks one
    window further out at a time, and keeps what it finds only where that is what
    ``MIN_FAR_SEEDED_SHARE`` of the line's pings picked. Both sides hear the same surface above
    the sonar, so it is followed first on both sides' picks together, then on each side's own from
    there (where a side's band lies outside the first window all along the line, the other side's
    picks lead it there; where each side's nearest surface differs, a side follows its own). A
    calm sea's band stays where it was recorded. The range can also follow what is not the band:
    a seabed lying along the line within ``MAX_WAVE_M`` of the recorded depth, or the water
    column's noise picks where they cluster; :func:`reject_surface_echo_on_sides` therefore keeps
    the reading at the recorded depth unless the one at this range explains more. A range whose
    median over the line (both sides) lies more than :func:`tolerance_m` before the recorded depth
    follows no waves, which move the band both ways about it, but a seabed nearer than the
    surface (a sonar deeper than its altitude): the recorded depth stands.
    """
    pings = next(iter(picks.values())).size
    surface = recorded_surface_range(surface_m, pings)
    if not np.isfinite(surface).any():
        return {side: np.full(pings, np.nan) for side in picks}
    spacing = float(np.median(spacing_m))
    window = surface_window_m(spacing)
    residuals = {side: p - surface for side, p in picks.items()}
    pooled = np.stack(list(residuals.values()))
    both = np.zeros(pings)
    for reach in np.arange(window, MAX_WAVE_M + window / 2, window):
        offset, seeded = _follow_waves(pooled, np.zeros(pings), window, window_pings, reach)
        if seeded > 0 and (reach == window or seeded >= MIN_FAR_SEEDED_SHARE):
            both = offset
            break
    followed = {side: surface + _follow_waves(r[None, :], both, window, window_pings)[0] for side, r in residuals.items()}
    # The seabed of a sonar deeper than its altitude lies before the surface range in every ping,
    # and the range walks onto it or is seeded there; read there, the seabed's echo is divided out
    # as the band and the band behind it re-tracked as the seabed (benchmarks/surface_echo.py,
    # --sonar speckled-40m, seed 48, 3 m / 2.3 m: 0.322 m too deep; its line median -0.7 m, where
    # the followed reading stood with the path tracker in that benchmark's shallow sets, at least -0.2 m).
    median_offset = np.nanmedian(np.concatenate([f - surface for f in followed.values()]))
    if median_offset < -tolerance_m(spacing):
        return {side: surface.copy() for side in picks}
    return followed


def _follow_waves(residuals: np.ndarray, offset: np.ndarray, window: float, window_pings: int,
                  first_window: float | None = None) -> tuple[np.ndarray, float]:
    """The surface's offset from the recorded depth per ping, followed from ``offset`` on the first
    picks' ``residuals`` from the recorded depth (``(sides, pings)``) as :func:`followed_surfaces`
    describes, and the share of pings the first step found the band near (``first_window`` of
    ``offset``, by default ``window``)."""
    sides, pings = residuals.shape
    index = np.arange(pings)
    for step in range(WAVE_STEPS):
        reach = first_window if step == 0 and first_window is not None else window
        with np.errstate(invalid="ignore"):
            near = (np.isfinite(residuals) & (np.abs(residuals - offset) <= reach)
                    & (np.abs(residuals) <= MAX_WAVE_M))
        windows = centred_windows(np.where(near, residuals, np.nan), window_pings)  # (sides, pings, width)
        width = windows.shape[-1]
        windows = windows.transpose(1, 0, 2).reshape(pings, -1)  # both sides' windows pooled
        valid = np.isfinite(windows).sum(axis=1) >= MIN_FOLLOWED_SHARE * width
        if step == 0:
            seeded = float(valid.mean())
        if not valid.any():
            break
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            median = np.nanmedian(windows[valid], axis=1)
        offset = np.clip(np.interp(index, index[valid], median), -MAX_WAVE_M, MAX_WAVE_M)
    return offset, seeded


def surface_picks(picks: np.ndarray, surface_m: np.ndarray | None, spacing_m: np.ndarray) -> np.ndarray:
    """Pings whose first pick lies within :func:`surface_window_m` of the surface range (step 1):
    the recorded depth, or where the waves moved it (:func:`followed_surfaces`)."""
    surface = recorded_surface_range(surface_m, picks.size)
    with np.errstate(invalid="ignore"):
        return np.abs(picks - surface) <= surface_window_m(float(np.median(spacing_m)))


def _kept_at_the_seabed(readings: dict[str, _SideReading], at_surface: dict[str, np.ndarray], spacing: float,
                        resolution_m: float = 0.0, nearby: np.ndarray | None = None) -> dict[str, _SideReading]:
    """Each side's readings with the surface picks that are the seabed itself, lying at the surface
    range, no longer rejected (module docs, step 5).

    The seabed found nearby is the running median of the new picks over ``DECISION_PINGS`` pings,
    both sides. A surface pick stands where it lies within :func:`separation_m` of it, or within
    :func:`tolerance_m` of it and beyond the other side's surface pick in the same ping by
    :func:`separation_m` (or the tracker's ``resolution_m``): both sides hear the same surface at
    the same range, so of two first returns in the surface window that one ping's sides put apart,
    the nearer is the band's onset (a wave trough over the sonar brings it nearer than the recorded
    depth says) and the further, where the seabed lies, the seabed. ``at_surface``: per side, the
    pings whose first pick lies at the surface range (:func:`surface_picks`); ``nearby``: that
    seabed, where the caller has it already (:func:`_seabed_nearby` of ``readings``).
    """
    nearby = _seabed_nearby(readings) if nearby is None else nearby
    apart = max(separation_m(spacing), resolution_m)
    out = {}
    for side, reading in readings.items():
        others = [np.where(at_surface[o], readings[o].picks, np.nan) for o in readings if o != side]
        nearest_other = np.fmin.reduce(others) if others else np.full(reading.picks.size, np.nan)
        with np.errstate(invalid="ignore"):
            seabed = np.abs(reading.picks - nearby) <= separation_m(spacing)
            behind = (at_surface[side] & (reading.picks >= nearest_other + apart)
                      & (np.abs(reading.picks - nearby) <= tolerance_m(spacing)))
        out[side] = dataclasses.replace(reading, rejected=reading.rejected & ~(seabed | behind))
    return out


def _dropped_beside_the_other_sides_band(readings: dict[str, _SideReading], band: np.ndarray, spacing: float,
                                         nearby: np.ndarray | None = None) -> dict[str, _SideReading]:
    """Each side's readings with a first pick rejected where, in the same ping, another side's
    surface pick is dropped as the band (``band``: where the line decided for it) and this one lies
    within :func:`surface_window_m` of it and more than :func:`tolerance_m` before the seabed the
    new picks find nearby (:func:`_seabed_nearby`).

    Both sides hear the same surface at the same range, but a side can pick the band in too few
    pings of a wave crest for its own range to follow it there (:func:`followed_surfaces`): its
    picks at the crest then lie outside its surface window and would stand alone where the other
    side's were dropped (benchmarks/surface_echo.py, sea state 4, seed 5, 2 m / 4 m: 3.8 % of pings
    off). A pick at the seabed nearby stands. ``nearby``: that seabed, where the caller has it
    already.
    """
    nearby = _seabed_nearby(readings) if nearby is None else nearby
    window, tolerance = surface_window_m(spacing), tolerance_m(spacing)
    out = {}
    for side, reading in readings.items():
        rejected = reading.rejected.copy()
        for other, theirs in readings.items():
            if other == side:
                continue
            dropped = np.where(theirs.rejected & band, theirs.picks, np.nan)
            with np.errstate(invalid="ignore"):
                beside = (~reading.take & ~reading.rejected & (np.abs(reading.picks - dropped) <= window)
                          & (reading.picks < nearby - tolerance))
            rejected |= beside
        out[side] = dataclasses.replace(reading, rejected=rejected)
    return out


def _without_repicks_beyond_a_shadow(readings: dict[str, _SideReading], at_surface: dict[str, np.ndarray],
                                     spacing: float) -> dict[str, _SideReading]:
    """Each side's readings with the new picks that lie beyond a shadow no longer taken, and their
    surface picks rejected instead (module docs, step 5).

    A new pick lies beyond a shadow where it is more than ``ASTRAY_REPICK`` times
    :func:`tolerance_m` beyond the lower quartile of the new picks over ``DECISION_PINGS`` pings,
    both sides. ``at_surface``: per side, the pings whose first pick lies at the surface range
    (:func:`surface_picks`); a ping whose first pick lies elsewhere keeps it.
    """
    if not any(r.take.any() for r in readings.values()):
        return readings
    nearest = _seabed_nearby(readings, _lower_quartile)
    limit = ASTRAY_REPICK * tolerance_m(spacing)
    out = {}
    for side, r in readings.items():
        astray = r.take & (np.nan_to_num(r.again - nearest) > limit)
        take = r.take & ~astray
        out[side] = dataclasses.replace(r, take=take, rejected=r.rejected | (astray & at_surface[side]),
                                        finding=dataclasses.replace(r.finding, repicked=int(take.sum())))
    return out


def _lower_quartile(values: np.ndarray, axis: int) -> np.ndarray:
    """The 25th percentile along ``axis``, ignoring NaN (a statistic for :func:`_seabed_nearby`)."""
    return np.nanpercentile(values, 25, axis=axis)


def _seabed_nearby(readings: dict[str, _SideReading],
                   statistic: Callable[..., np.ndarray] = np.nanmedian) -> np.ndarray:
    """Per ping, the running median (or ``statistic``) over ``DECISION_PINGS`` pings of the new picks
    (both sides' mean where both have one); NaN where there are none."""
    new = np.stack([np.where(r.take, r.again, np.nan) for r in readings.values()])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # pings with no new pick on either side
        per_ping = np.nanmean(new, axis=0)
    return running_statistic(per_ping, DECISION_PINGS, statistic)  # even: one ping more, centred


def _bins(range_m: np.ndarray, spacing_m: np.ndarray) -> np.ndarray:
    """Index of the range bin whose centre is nearest each slant range (a pick gives its own bin); 0 where NaN."""
    return np.round(np.nan_to_num(range_m / spacing_m - 0.5, nan=0.0)).astype(np.int64)


class _WindowMeans:
    """Means of each ping's values over windows of samples, from one cumulative sum."""

    def __init__(self, values: np.ndarray) -> None:
        self.n = values.shape[1]
        self.rows = np.arange(values.shape[0])
        self.cumulative = prefix_sums(values)

    def mean(self, start: np.ndarray, end: np.ndarray) -> np.ndarray:
        """Mean over samples ``[start, end)`` of each ping."""
        c = self.cumulative
        return (c[self.rows, end] - c[self.rows, start]) / np.maximum(end - start, 1)

    def after(self, index: np.ndarray, width: int) -> np.ndarray:
        """Mean over the ``width`` samples from ``index`` on (fewer at the end of the ping)."""
        return self.mean(index, np.minimum(index + width, self.n))

