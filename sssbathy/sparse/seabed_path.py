"""The first seabed return of one side of a waterfall, followed from ping to ping as one path.

A per-ping edge detector fails where the echo under the track is weak: one speckle edge in the
water column, or a bright patch further out, wins a ping on its own. This module instead scores
every range bin of every ping as a boundary between water column and seabed, and then finds the
one boundary per ping that scores best over the whole line while moving by at most a few bins
from one ping to the next (dynamic programming, as in a Viterbi decoder).

Boundary score
    Each ping is log-compressed and smoothed (a few pings, three samples), and its samples are
    split into a dark class (water column, shadows: no seabed echo) and a bright one by Otsu's
    criterion. The threshold lies ``noise_sigmas`` robust spreads of the dark class above its
    median (never above the middle between the classes): the lowest level that noise alone
    rarely reaches. A threshold set as a share of the seabed's level fails on low-count data,
    where the water column's speckle is most of the way up to a weak nadir echo.
    With ``z`` the intensity less the threshold, scaled by the contrast between the classes, a
    boundary at bin ``b`` scores ``-sum(z[start:b])``: every water-column sample nearer than
    ``b`` that is brighter than the threshold, and every seabed sample beyond it that is darker,
    counts against it. The maximum is at the first sustained crossing of the threshold: a short
    blip in the water column (a fish, the surface echo) adds little before the score falls again,
    and an acoustic shadow further out cannot win, since reaching it means passing all the bright
    seabed before it. The boundary also loses what is dark in the ``persist_m`` after it (range
    beyond the end of the ping counts as dark), so that a long faint far range, which in shallow
    water recorded to a long range outweighs the seabed before it, cannot draw the path to the end
    of the ping; what is bright after it adds nothing, so a clean onset scores as before.

Path
    ``score[k, b] - step_penalty * |b - b_prev|`` summed over pings, with ``|b - b_prev|`` at
    most ``max_step_m`` per ping. A ping gets NaN when its samples do not fall into two clearly
    different classes (no seabed in view), nor those up to its pick and just after it
    (:func:`two_classes_up_to`, on a first pass), and its pick is no clear step either
    (:func:`clear_step_at`), or when its pick is not followed by mostly bright
    samples (less than half of the next ``persist_m`` above the threshold), so that a ping
    without seabed does not get a made-up pick.

Far range as dark as the water
    In shallow water recorded to a long range, the seabed can be bright for a few metres and then
    as dark as the water column for tens of metres; that darkness, counted as water, draws the
    path to the end of the ping, where no pick passes the tests. Where a ping is left without
    seabed behind a long bright stretch (:func:`first_bright_stretch_end`), a second path is run
    on scores that no longer count darkness beyond that stretch as water, and the ping takes its
    pick where it passes the same tests. Not for every ping: a surface band is such a stretch too,
    and the water behind it is water (the first pass would take the band, and the re-track behind
    it lies a few centimetres before the seabed that the first pass finds).
"""

from __future__ import annotations

import numpy as np

from sssbathy.intensity import prefix_sums, running_mean


MIN_CONTRAST_SIGMAS = 3.0
# A seabed onset that stands out on its own (clear_step_at): well above the two-class contrast
# (MIN_CONTRAST_SIGMAS), since it is judged against the few samples just before it rather than the
# whole ping's dark class, and a weak onset let through this way is picked late.
CLEAR_STEP_SIGMAS = 8.0


def range_smoothing_samples(spacing_m: float, range_smoothing_m: float | None) -> int:
    """Box width across range (samples): three, or the odd count covering ``range_smoothing_m``
    (at least three) when it is given.

    Three samples is the default whatever the sample spacing: on the same simulated line recorded
    with 1,024 and with 6,000 samples it gives the same weak-echo error, and a fixed 0.15 m, tried
    instead, made clean echoes at fine spacing 7 cm earlier and the real Iver2 line worse
    (docs/sparse.md, "Sample count"; ``benchmarks/tracker_resolution.py``).
    """
    if range_smoothing_m is None:
        return 3
    return max(3, int(round(range_smoothing_m / max(spacing_m, 1e-9))) | 1)


def persist_bins(persist_m: float, spacing_m: float) -> int:
    """``persist_m`` in range bins: how far past a boundary the seabed must stay bright (at least two bins)."""
    return max(2, int(round(persist_m / spacing_m)))


def smoothed_log(image: np.ndarray, ping_smoothing: int, range_samples: int = 3) -> np.ndarray:
    """Log-compressed intensities, box-smoothed over ``ping_smoothing`` pings and ``range_samples`` samples."""
    log_image = np.log1p(np.maximum(image.astype(np.float64), 0.0))
    return running_mean(running_mean(log_image, ping_smoothing, axis=0), range_samples, axis=1)


def ring_down_end(image: np.ndarray) -> np.ndarray:
    """Index of the first sample after the leading run of saturated (top-valued) samples, per ping."""
    data = image.astype(np.float64)
    top = np.iinfo(image.dtype).max if np.issubdtype(image.dtype, np.integer) else np.inf
    saturated_top = min(top, float(np.max(data))) if data.size else 0.0
    return np.argmax(data < 0.999 * saturated_top, axis=1)


def first_recorded(image: np.ndarray) -> np.ndarray:
    """Index of the first non-zero sample per ping (0 when the ping starts with a non-zero one).

    A leading run of zeros is range the sonar did not record (the near range of an XTF TimeDelay,
    which readers.xtf pads with zeros): it is no water column, and the step from it to the first
    recorded sample is no seabed edge.
    """
    return np.argmax(image > 0, axis=1)


def two_class_levels(values: np.ndarray, valid: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per ping, split the valid samples into a dark and a bright class (Otsu's criterion).

    Returns the dark class's median and robust spread (1.4826 MAD) and the bright class's median.
    The dark class is what carries no seabed echo: the water column, acoustic shadows.
    """
    pings, n = values.shape
    counts = valid.sum(axis=1)
    ordered = np.sort(np.where(valid, values, np.inf), axis=1)
    dark_median = np.full(pings, np.nan)
    dark_spread = np.full(pings, np.nan)
    bright_median = np.full(pings, np.nan)
    for k in np.flatnonzero(counts >= 8):
        v = ordered[k, : counts[k]]
        m = v.size
        c = np.cumsum(v)
        i = np.arange(1, m)  # the dark class is v[:i]
        mean_dark = c[:-1] / i
        mean_bright = (c[-1] - c[:-1]) / (m - i)
        between = i * (m - i) * (mean_bright - mean_dark) ** 2
        split = int(i[np.argmax(between)])
        dark = v[:split]
        dark_median[k] = np.median(dark)
        dark_spread[k] = 1.4826 * np.median(np.abs(dark - dark_median[k]))
        bright_median[k] = np.median(v[split:])
    return dark_median, dark_spread, bright_median


def boundary_scores(image: np.ndarray, spacing_m: float, *, blanking_m: float, ping_smoothing: int,
                    noise_sigmas: float, persist_m: float, range_smoothing_m: float | None = None,
                    no_seabed_end: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Score of a water/seabed boundary at every bin of every ping (module docs), ``z``,
    whether each ping has a seabed class at all, and each ping's first valid sample.

    Bins inside the ring-down and blanking get ``-inf``. A ping "has seabed" when its bright
    class lies at least ``MIN_CONTRAST_SIGMAS`` spreads of the dark class above it: pure noise,
    split in two, gives 1.9-2.5 (1st and 50th percentile of Poisson counts).

    ``no_seabed_end``, where given, is per ping the first bin that may be seabed (the samples from
    the first valid one up to it are known to be water column, or a surface band divided down to
    it): the threshold is then at most what those samples exceed once in twenty
    (:func:`no_seabed_threshold`).
    """
    x = smoothed_log(image, ping_smoothing, range_smoothing_samples(spacing_m, range_smoothing_m))
    pings, n = x.shape
    start = np.maximum(ring_down_end(image) + int(round(blanking_m / spacing_m)), first_recorded(image))
    valid = np.arange(n)[None, :] >= start[:, None]
    dark, spread, bright = two_class_levels(x, valid)
    contrast = np.maximum(np.nan_to_num(bright - dark), 1e-3)
    # Above the noise of the dark class, but never above the middle between the classes.
    threshold = np.nan_to_num(dark) + np.minimum(noise_sigmas * np.nan_to_num(spread), 0.5 * contrast)
    if no_seabed_end is not None:
        threshold = np.fmin(threshold, no_seabed_threshold(x, start, no_seabed_end))
    z = np.where(valid, (x - threshold[:, None]) / contrast[:, None], 0.0)
    score = scores_from(z, valid, persist_bins(persist_m, spacing_m))
    has_seabed = np.isfinite(dark) & (bright - dark >= MIN_CONTRAST_SIGMAS * np.maximum(spread, 1e-6))
    return score, z, has_seabed, start


def scores_from(z: np.ndarray, valid: np.ndarray, persist: int, water_before: np.ndarray | None = None) -> np.ndarray:
    """The boundary score of every bin (module docs) from the scaled intensities ``z``.

    ``water_before``, where given, is per ping the bin from which on darkness no longer counts as
    water column in front of a boundary (:func:`first_bright_stretch_end`).
    """
    n = z.shape[1]
    cumulative = prefix_sums(z)
    if water_before is None:
        before = cumulative[:, :-1]
    else:
        water_z = np.where(np.arange(n)[None, :] < np.asarray(water_before)[:, None], z, np.maximum(z, 0.0))
        before = prefix_sums(water_z)[:, :-1]
    # Range beyond the end of the ping counts as dark: a boundary there has no seabed after it.
    beyond = np.maximum(np.arange(n) + persist - n, 0)
    after = cumulative[:, np.minimum(np.arange(n) + persist, n)] - cumulative[:, :-1] - beyond
    return np.where(valid, np.minimum(after, 0.0) - before, -np.inf)


SEABED_STRETCH_PERSISTS = 3
SEABED_STRETCH_SHARE = 0.75
# A long bright stretch (first_bright_stretch_end): this many persist_m with this share of it above
# the threshold, longer than the seabed's onset must stay bright (persist_m) by far.


def first_bright_stretch_end(z: np.ndarray, start: np.ndarray, persist: int) -> np.ndarray:
    """Per ping, the end bin of its first long bright stretch from ``start`` on (the number of bins where none)."""
    pings, n = z.shape
    span = SEABED_STRETCH_PERSISTS * persist
    ends = np.arange(span, n + 1)
    if ends.size == 0:
        return np.full(pings, n)
    count = prefix_sums(z > 0)
    stretch = ((count[:, ends] - count[:, ends - span]) >= SEABED_STRETCH_SHARE * span) & (ends - span >= start[:, None])
    return np.where(stretch.any(axis=1), ends[np.argmax(stretch, axis=1)], n)


MIN_NO_SEABED_SAMPLES = 8
NO_SEABED_QUANTILE = 0.95


def no_seabed_threshold(x: np.ndarray, start: np.ndarray, no_seabed_end: np.ndarray) -> np.ndarray:
    """Per ping, the :data:`NO_SEABED_QUANTILE` quantile of the samples known to hold no seabed,
    ``x[start:no_seabed_end]``; NaN where there are fewer than :data:`MIN_NO_SEABED_SAMPLES`.

    Otsu's split (:func:`two_class_levels`) describes the water column only when the water and the
    seabed are the ping's two main classes. Where the water is a short stretch of a long ping (a
    sonar near the surface, its surface band divided out: :mod:`sssbathy.sparse.surface_echo`),
    a seabed that is bright near nadir and darker further out splits into the two classes
    instead, the "dark" class is dim seabed, and a weak nadir onset falls below the threshold. A
    high quantile rather than a robust spread: what is left of the band where it was divided out
    (its onset moves with the waves) is a few bright samples that a median and MAD would ignore.
    """
    pings = x.shape[0]
    out = np.full(pings, np.nan)
    end = np.minimum(np.asarray(no_seabed_end, dtype=np.int64), x.shape[1])
    for k in np.flatnonzero(end - start >= MIN_NO_SEABED_SAMPLES):
        out[k] = float(np.quantile(x[k, start[k] : end[k]], NO_SEABED_QUANTILE))
    return out


def clear_step_at(z: np.ndarray, start: np.ndarray, bins: np.ndarray, persist: int) -> np.ndarray:
    """Whether each ping steps up at ``bins[k]`` by at least ``CLEAR_STEP_SIGMAS`` spreads of what precedes it.

    The mean of the next ``persist`` samples less the mean of the (up to) ``persist`` before, from
    the ping's first valid sample ``start`` on, against the spread of those before. This catches
    the pings that the two-class test of :func:`boundary_scores` misses because their darker
    samples are not only water: in shallow water with a long range, a faint far range and a
    surface echo join the water column in the dark class and widen it, though the seabed's onset
    stands out against the water just before it.
    """
    pings, n = z.shape
    rows = np.arange(pings)
    c1 = prefix_sums(z)
    c2 = prefix_sums(z * z)
    lo = np.maximum(bins - persist, start)
    hi = np.minimum(bins + persist, n)
    count_before = bins - lo
    ok = (count_before >= 3) & (hi - bins >= 3)
    before = np.maximum(count_before, 1)
    mean_before = (c1[rows, bins] - c1[rows, lo]) / before
    var_before = np.maximum((c2[rows, bins] - c2[rows, lo]) / before - mean_before**2, 0.0)
    mean_after = (c1[rows, hi] - c1[rows, bins]) / np.maximum(hi - bins, 1)
    return ok & (mean_after - mean_before >= CLEAR_STEP_SIGMAS * np.sqrt(var_before))


def two_classes_up_to(z: np.ndarray, start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Whether each ping's samples from ``start`` up to ``end`` (the pick and the ``persist_m``
    after it) fall into two clearly different classes, as :func:`boundary_scores` asks of the
    whole ping.

    Where the water is a short stretch of a long ping (a sonar near the surface over a shallow
    seabed), the whole ping's classes can be bright and dim seabed, too close for the test, though
    the water before the pick and the seabed after it differ clearly (a simulated 40 m range,
    K-distributed speckle, sonar 1.5 m over 2.4 m: 58 pings in a row left untracked). Pure noise
    split in two fails this test too, whatever stretch of it is taken. ``z`` is any per-ping
    increasing affine map of the intensities: the test does not change under one.

    :func:`follow_first_return` asks it on a first pass only: a re-track behind a surface band
    knows its water (``no_seabed_end``) and sets its threshold by it, and there the extra picks
    this test lets through, in the band where the seabed lies at the surface range, changed which
    picks the band's checks drop (benchmarks/surface_echo.py, seed 6, sonar 2 m over 2.3 m: 0.0 %
    of pings off became 8.1 %).
    """
    bins = np.arange(z.shape[1])[None, :]
    window = (bins >= start[:, None]) & (bins < np.asarray(end)[:, None])
    dark, spread, bright = two_class_levels(z, window)
    return np.isfinite(dark) & (bright - dark >= MIN_CONTRAST_SIGMAS * np.maximum(spread, 1e-6))


def best_path(score: np.ndarray, max_step: int, step_penalty: float) -> np.ndarray:
    """Bin per ping maximising the summed score less ``step_penalty`` per bin moved between pings.

    Moves are limited to ``max_step`` bins per ping. Exact (dynamic programming); ``O(pings x bins
    x max_step)`` time and one byte per ping and bin for the back-pointers.
    """
    pings, n = score.shape
    if pings == 0:
        return np.zeros(0, dtype=np.int64)
    max_step = int(min(max(max_step, 0), 127, n - 1))
    # A large finite floor instead of -inf, so that differences stay defined.
    floor = -1e12
    s = np.where(np.isfinite(score), score, floor)
    total = s[0].copy()
    back = np.zeros((pings, n), dtype=np.int8)
    for k in range(1, pings):
        best = total.copy()
        step = np.zeros(n, dtype=np.int8)
        for d in range(1, max_step + 1):
            cost = step_penalty * d
            # From bin j - d (moving out by d) and from bin j + d (moving in by d).
            for shift in (d, -d):
                candidate = np.full(n, floor)
                if shift > 0:
                    candidate[shift:] = total[:-shift] - cost
                else:
                    candidate[:shift] = total[-shift:] - cost
                better = candidate > best
                best[better] = candidate[better]
                step[better] = shift
        total = best + s[k]
        back[k] = step
    path = np.empty(pings, dtype=np.int64)
    path[-1] = int(np.argmax(total))
    for k in range(pings - 1, 0, -1):
        path[k - 1] = path[k] - back[k, path[k]]
    return path


def follow_first_return(image: np.ndarray, spacing_m: float, *, blanking_m: float, persist_m: float,
                        ping_smoothing: int, noise_sigmas: float, max_step_m: float, step_penalty: float,
                        range_smoothing_m: float | None = None, no_seabed_end: np.ndarray | None = None,
                        earliest: np.ndarray | None = None) -> np.ndarray:
    """Slant range (m) of the first seabed return along one side at a constant sample spacing; NaN where none.

    ``no_seabed_end``: per ping, the first bin that may be seabed, where known (:func:`boundary_scores`);
    ``earliest``: per ping, the first bin the path may pass through (no seabed is looked for before it)."""
    pings, n = image.shape
    picks = np.full(pings, np.nan)
    if pings == 0 or n < 4:
        return picks
    score, z, has_seabed, start = boundary_scores(image, spacing_m, blanking_m=blanking_m, ping_smoothing=ping_smoothing,
                                           noise_sigmas=noise_sigmas, persist_m=persist_m, range_smoothing_m=range_smoothing_m,
                                           no_seabed_end=no_seabed_end)
    if earliest is not None:
        score = np.where(np.arange(n)[None, :] < np.asarray(earliest)[:, None], -np.inf, score)
    max_step = max(1, int(round(max_step_m / spacing_m)))
    persist = persist_bins(persist_m, spacing_m)
    path = best_path(score, max_step, step_penalty)
    good = _accepted(score, z, has_seabed, start, path, persist, first_pass=no_seabed_end is None)
    # Where the path found no seabed behind a long bright stretch, what lies beyond that stretch is
    # dim far seabed rather than water: in shallow water over a long range, darkness that outlasts
    # the seabed's bright start draws the path to the ping's end (benchmarks/surface_echo.py,
    # --sonar range-50m, seed 20, 1 m over 2 m: no pick in 99 % of the pings). Only there, since
    # a surface band is such a stretch too, and the water behind it is water.
    if good.all():
        picks[:] = (path + 0.5) * spacing_m
        return picks
    stretch_end = first_bright_stretch_end(z, start if no_seabed_end is None else np.maximum(start, no_seabed_end), persist)
    lost = ~good & (stretch_end <= path)
    if lost.any():
        valid = np.isfinite(score)
        second = best_path(scores_from(z, valid, persist, stretch_end), max_step, step_penalty)
        found = lost & _accepted(score, z, has_seabed, start, second, persist, first_pass=no_seabed_end is None)
        path, good = np.where(found, second, path), good | found
    picks[good] = (path[good] + 0.5) * spacing_m
    return picks


def _accepted(score: np.ndarray, z: np.ndarray, has_seabed: np.ndarray, start: np.ndarray, path: np.ndarray,
              persist: int, first_pass: bool) -> np.ndarray:
    """Whether each ping's pick on ``path`` is seabed (module docs, "Path")."""
    pings, n = z.shape
    rows = np.arange(pings)
    bright = prefix_sums(z > 0)
    end = np.minimum(path + persist, n)
    share_bright = (bright[rows, end] - bright[rows, path]) / np.maximum(end - path, 1)
    has_seabed = has_seabed | clear_step_at(z, start, path, persist)
    undecided = np.flatnonzero(~has_seabed)
    if first_pass and undecided.size:
        # Only where the other tests found no seabed: the split sorts each ping's window.
        has_seabed[undecided] = two_classes_up_to(z[undecided], start[undecided], end[undecided])
    return has_seabed & np.isfinite(score[rows, path]) & (share_bright >= 0.5) & (path + persist <= n)
