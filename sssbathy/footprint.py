"""Swath footprints: the seabed area each line images, as shapely polygons (nadir gap excluded)."""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry

from sssbathy.geometry import PORT, STARBOARD, ground_offsets, to_map
from sssbathy.intensity import true_runs
from sssbathy.products import DepthEstimate
from sssbathy.swath import Swath


MAX_QUADS_PER_RUN = 2000  # a longer run is sampled every few pings: the outline is simplified to 0.5 m anyway


def line_footprint(swath: Swath, estimate: DepthEstimate, simplify_m: float = 0.5) -> BaseGeometry:
    """Union of the port and starboard strips covered by placed pixels of ``swath``.

    Each strip is the union of quadrilaterals between consecutive pings' nearest and farthest
    placed pixels, so the nadir gap between the two strips stays open, and a strip that folds
    over itself in a tight turn or a loop still covers all it saw (one polygon around the whole
    strip would be self-intersecting there, and making it valid drops the parts covered twice).
    Pings with no placed pixel split the strip.
    """
    quads: list[Polygon] = []
    for side, depth in ((PORT, estimate.port_depth_m), (STARBOARD, estimate.starboard_depth_m)):
        along, across, valid = ground_offsets(swath, depth)
        has = valid.any(axis=1)
        if has.sum() < 2:
            continue
        inner_idx = np.argmax(valid, axis=1)
        outer_idx = valid.shape[1] - 1 - np.argmax(valid[:, ::-1], axis=1)
        rows = np.arange(swath.n_pings)
        pick = lambda idx: (along[rows, idx], across[rows, idx])  # noqa: E731
        ie, in_ = to_map(swath, *pick(inner_idx), side)
        oe, on = to_map(swath, *pick(outer_idx), side)
        for run in true_runs(has):
            if run.size < 2:
                continue
            step = max(1, int(np.ceil((run.size - 1) / MAX_QUADS_PER_RUN)))
            k = np.unique(np.r_[run[::step], run[-1]])
            a, b = k[:-1], k[1:]
            rings = np.stack([np.c_[ie[a], in_[a]], np.c_[ie[b], in_[b]], np.c_[oe[b], on[b]], np.c_[oe[a], on[a]],
                              np.c_[ie[a], in_[a]]], axis=1)
            finite = np.isfinite(rings).all(axis=(1, 2))
            # A quad whose edges cross (consecutive fans crossing at far range in a turn) would be made
            # valid as two triangles with a slit between them; what the two pings cover is its hull.
            quads.extend(shapely.convex_hull(shapely.polygons(rings[finite])))
    if not quads:
        return MultiPolygon()
    merged = shapely.union_all(quads)
    return merged.simplify(simplify_m, preserve_topology=True) if simplify_m > 0 else merged
