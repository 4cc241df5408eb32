"""The sparse depths of a line carried over its waterfall: gaps bridged along track, the nadir
depth under the sonar, and the interpolation of every associated sounding over a side.

A method step shared by the estimators (``estimators.flat``, ``estimators.sparse_interp``,
``estimators.shading``), the network's inputs (``nn.inputs``), the survey check and the bottom
tracker, so it lives below all of them.
"""

from __future__ import annotations

import numpy as np

from sssbathy.errors import DataError
from sssbathy.intensity import running_statistic
from sssbathy.products import SparseDepth, SparseImage
from sssbathy.swath import Swath


def bridge_gaps(values: np.ndarray, max_gap: int) -> np.ndarray:
    """Linearly interpolate NaN runs of at most ``max_gap`` samples between finite values."""
    out = np.asarray(values, dtype=np.float64).copy()
    finite = np.flatnonzero(np.isfinite(out))
    if finite.size < 2 or max_gap <= 0:
        return out
    missing = np.flatnonzero(~np.isfinite(out))
    missing = missing[(missing > finite[0]) & (missing < finite[-1])]
    if missing.size == 0:
        return out
    right = np.searchsorted(finite, missing)
    gap = finite[right] - finite[right - 1] - 1
    fill = missing[gap <= max_gap]
    out[fill] = np.interp(fill, finite, out[finite])
    return out


MIN_DEPARTURE_SAMPLES = 20
"""How many measured stretches of the same shape :func:`bridging_departure_m` asks for before it
trusts their RMS; with fewer, it falls back to the measured values' standard deviation."""


def bridging_departure_m(measured: np.ndarray, filled: np.ndarray, end_offsets: np.ndarray | None = None) -> np.ndarray:
    """Per sample, how far a bridged value can lie from the truth: the RMS departure of the
    ``measured`` values themselves from the same bridge over the same span, elsewhere in the series.

    ``filled`` is ``measured`` with some NaN samples filled: between two measured samples by the
    straight line joining them, or beyond the last measured one at an end by holding it. For a
    sample ``d`` into a gap whose measured ends are ``span`` apart, the RMS is taken over every
    measured triple ``(j, j + d, j + span)`` of ``measured[j + d]`` minus the line from
    ``measured[j]`` to ``measured[j + span]`` at ``j + d``; held at ``d`` from the nearest measured
    sample, over every measured pair ``(j, j + d)`` of their difference. So a bridge over a rough or
    sloping seabed, or a long one, is as uncertain as the line shows such bridges to be; the measured
    values' own scatter is in it too. With fewer than :data:`MIN_DEPARTURE_SAMPLES` such triples or
    pairs, the measured values' standard deviation stands in.

    ``end_offsets``, per measured sample, how far it may lie off (:func:`offsets_beside_gaps`): the
    gap's ends' are added in quadrature, weighted along the bridge by the distance to each end (held,
    the end's), as a bridge carries its ends' errors. 0 at measured samples; NaN where ``filled`` is.
    """
    measured = np.asarray(measured, dtype=np.float64)
    out = np.where(np.isfinite(filled), 0.0, np.nan)
    has = np.isfinite(measured)
    index = np.flatnonzero(has)
    if index.size == 0:
        return out
    fallback = float(np.std(measured[has]))
    n = measured.size
    cache: dict[tuple[int, int], float] = {}

    def rms(span: int, d: int) -> float:
        # span 0: held d from the nearest measured sample (symmetric, so one direction serves both ends).
        if (span, d) not in cache:
            length = n - max(span, d)
            if length <= 0:
                cache[span, d] = fallback
            else:
                j = np.arange(length)
                if span:
                    ok = has[j] & has[j + d] & has[j + span]
                    line = (measured[j] * (span - d) + measured[j + span] * d) / span
                else:
                    ok, line = has[j] & has[j + d], measured[j]
                departure = (measured[j + d] - line)[ok]
                enough = departure.size >= MIN_DEPARTURE_SAMPLES
                cache[span, d] = float(np.sqrt(np.mean(departure**2))) if enough else fallback
        return cache[span, d]

    offset = np.zeros(n) if end_offsets is None else np.nan_to_num(end_offsets)
    for i in np.flatnonzero(np.isfinite(filled) & ~has):
        after = int(np.searchsorted(index, i))
        left = int(index[after - 1]) if after > 0 else None
        right = int(index[after]) if after < index.size else None
        if left is not None and right is not None:
            span, d = right - left, i - left
            ends = (offset[left] * (span - d) + offset[right] * d) / span
            out[i] = np.hypot(rms(span, d), ends)
        else:
            end = left if left is not None else right
            out[i] = np.hypot(rms(0, abs(i - end)), offset[end])
    return out


def within_reach(mask: np.ndarray, reach: int) -> np.ndarray:
    """Per sample, whether a True sample of ``mask`` lies at most ``reach`` samples away (itself too)."""
    mask = np.asarray(mask, dtype=bool)
    marked = np.flatnonzero(mask)
    if marked.size == 0:
        return np.zeros(mask.size, dtype=bool)
    samples = np.arange(mask.size)
    after = np.searchsorted(marked, samples)
    before, after = marked[np.maximum(after - 1, 0)], marked[np.minimum(after, marked.size - 1)]
    return np.minimum(np.abs(samples - before), np.abs(after - samples)) <= reach


def offsets_beside_gaps(measured: np.ndarray, trend_samples: int, reach: int) -> np.ndarray:
    """Per sample, how far a measured sample within ``reach`` samples of a missing one lies from the
    running median of ``measured`` over ``trend_samples``; 0 at the other measured samples, NaN at
    missing ones. A value beside a gap can be what went astray there (a pick on its way into a
    surface band whose picks were dropped), so it is as uncertain as it departs from the line."""
    measured = np.asarray(measured, dtype=np.float64)
    has = np.isfinite(measured)
    out = np.where(has, 0.0, np.nan)
    beside = has & within_reach(~has, reach)
    if not beside.any():
        return out
    trend = running_statistic(measured, trend_samples, np.nanmedian)
    out[beside] = np.abs(measured[beside] - trend[beside])
    return out


def own_altitude(swath: Swath, sparse: SparseDepth) -> np.ndarray:
    """Per ping, the seabed depth below the sonar from the line's own nadir depth, every gap bridged
    (all NaN for a line without one)."""
    return bridge_gaps(sparse.soundings.nadir_depth_m - swath.sensor_depth_m, 10**9)


def nadir_depth(swath: Swath, sparse: SparseDepth) -> np.ndarray:
    """Per ping, the seabed depth under the sonar: the line's own soundings, or, for a line that
    has none (``fraction`` < 1), the associated sounding nearest to nadir (NaN where neither)."""
    own = sparse.soundings.nadir_depth_m
    return own if np.isfinite(own).any() else nadir_from_image(swath, sparse.image)


def nadir_from_image(swath: Swath, image: SparseImage) -> np.ndarray:
    """Per ping, the seabed depth of the associated sounding nearest to nadir (NaN where none)."""
    out = np.full(swath.n_pings, np.nan)
    for values, mask in ((image.port, image.port_mask), (image.starboard, image.starboard_mask)):
        has = mask.any(axis=1)
        first = np.argmax(mask, axis=1)
        depth = values[np.arange(swath.n_pings), first] + swath.sensor_depth_m
        better = has & ~(np.isfinite(out) & (out <= depth))
        out = np.where(better, depth, out)
    return out


def nadir_altitude(swath: Swath, sparse: SparseDepth) -> np.ndarray:
    """Per ping, the seabed depth below the sonar from :func:`nadir_depth`, every gap bridged
    (all NaN where there is no nadir depth at all)."""
    return bridge_gaps(nadir_depth(swath, sparse) - swath.sensor_depth_m, 10**9)


# The nadir-anchored interpolation (see sparse_surface); fixed, because networks are trained on it.
NADIR_TREND_WINDOW_M = 10.0  # along-track running median that separates the nadir depth's trend from local relief
NADIR_DECAY_M = 2.0  # how far beyond the first return a ping's local nadir relief still counts


def sparse_surface(swath: Swath, sparse: SparseDepth, side: str, r_s: np.ndarray,
                   anchored: bool = True, pings: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Depth below the sonar interpolated from the sparse depths over ``r_s`` ``(pings, n)``, and the distance (m) to the nearest sounding.

    With ``pings``, ``r_s`` is instead one slant range per entry of ``pings`` (points, not a grid).

    Known points: the line's own nadir depth at the first return and every sounding associated
    into ``side`` of the waterfall. The interpolation is anchored on each ping's own nadir depth
    ``h_k``, split into its along-track trend ``t_k`` (running median over
    :data:`NADIR_TREND_WINDOW_M`) and the local relief ``n_k = h_k - t_k`` (a boulder under the
    track). At slant range ``r`` of ping ``k``, with ``u = r - h_k`` the range beyond its first
    return, the prior is ``t_k + n_k exp(-u / NADIR_DECAY_M) + e(along, u)``, where ``e`` is
    interpolated linearly over (along-track distance, ``u``) from 0 at every first return and from
    what each associated sounding leaves over, nearest value outside their hull. So every first
    return gets exactly its ping's nadir depth; the trend carries across the swath; the local
    relief fades within a few metres; and a line with nothing associated is flat per ping near
    the track and follows the trend further out.

    Why not interpolate the depth itself over (along track, slant range) (``anchored=False``,
    what checkpoints whose metadata names no prior were trained with): the first returns lie on
    the curve ``r = h(along)``, which boulders and roughness make jagged, and a pixel just beyond
    one ping's first return is interpolated from the first returns of its neighbours at other
    ranges: on the hilly held-out survey D1 the near-track depths came out 0.25 m too deep on
    average, against 0.02 m for a flat seabed at the same nadir depths. Why not simply add ``h_k``
    everywhere: a boulder's height under the track would then be carried to the far end of the
    swath (worse by 10 % on the flat held-out survey D2).

    ``r_s`` may be at the line's samples or at coarser range bins. The distance is measured in the
    same plane as the interpolation.
    """
    # scipy is imported here, not at the top: it takes a third of a second, and listing or
    # validating stages should not pay it.
    from scipy.interpolate import LinearNDInterpolator  # noqa: PLC0415
    from scipy.ndimage import median_filter  # noqa: PLC0415
    from scipy.spatial import cKDTree  # noqa: PLC0415

    along = np.r_[0.0, np.cumsum(np.hypot(np.diff(swath.x), np.diff(swath.y)))]
    nadir = nadir_altitude(swath, sparse)
    has = np.isfinite(nadir)
    mask = getattr(sparse.image, f"{side}_mask")
    k, i = np.nonzero(mask)
    native_r = (i + 0.5) * swath.sample_spacing_m[k]
    associated = getattr(sparse.image, side)[k, i].astype(np.float64)
    if anchored and has.any():
        h = np.interp(np.arange(swath.n_pings), np.flatnonzero(has), nadir[has])  # ends extended
        spacing = float(np.median(np.diff(along))) if swath.n_pings > 1 else 1.0
        size = max(1, int(round(NADIR_TREND_WINDOW_M / max(spacing, 1e-6))) | 1)
        trend = median_filter(h, size=size, mode="nearest")

        def model(ping: np.ndarray, u: np.ndarray) -> np.ndarray:
            """The part of the prior that is not interpolated: trend plus fading local relief."""
            return trend[ping] + (h - trend)[ping] * np.exp(-np.maximum(u, 0.0) / NADIR_DECAY_M)

        u_assoc = native_r - h[k]
        points = np.concatenate([np.c_[along[k], u_assoc], np.c_[along[has], np.zeros(int(has.sum()))]])
        values = np.concatenate([associated - model(k, u_assoc), np.zeros(int(has.sum()))])
        u_query = r_s - (h[:, None] if pings is None else h[pings])
        added = model(np.arange(swath.n_pings)[:, None] if pings is None else pings, u_query)
    else:  # the depths themselves over slant range
        points = np.concatenate([np.c_[along[k], native_r], np.c_[along[has], nadir[has]]])
        values = np.concatenate([associated, nadir[has]])
        u_query = r_s
        added = np.zeros(r_s.shape)
    if values.size == 0:
        raise DataError(f"{swath.source}: no sparse depth to interpolate")
    query_along = np.repeat(along, r_s.shape[1]) if pings is None else along[pings]
    query = np.c_[query_along, u_query.ravel()]
    dz = np.full(len(query), np.nan)
    if values.size >= 3 and np.ptp(points[:, 0]) > 0 and np.ptp(points[:, 1]) > 0:
        try:
            dz = LinearNDInterpolator(points, values)(query)
        except Exception:  # degenerate (collinear) layouts: nearest only
            pass
    # One tree and one query give both the nearest value (what scipy's NearestNDInterpolator
    # gives: the same tree, so the same neighbour) and the distance channel.
    distance, index = cKDTree(points).query(query, k=1)
    found = np.isfinite(distance)  # a query point with a NaN coordinate has no neighbour
    nearest = np.full(len(query), np.nan)
    nearest[found] = values[index[found]]
    dz = np.where(np.isfinite(dz), dz, nearest).reshape(r_s.shape) + added
    return dz, distance.reshape(r_s.shape)
