"""Swath footprints: the seabed area each line images, as shapely polygons (nadir gap excluded)."""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry

from sssbathy.geometry import PORT, STARBOARD, to_map
from sssbathy.products import DepthEstimate
from sssbathy.swath import Swath
from sssbathy.geometry import ground_offsets


def line_footprint(swath: Swath, estimate: DepthEstimate, simplify_m: float = 0.5) -> BaseGeometry:
    """Union of the port and starboard strips covered by placed pixels of ``swath``.

    Each strip is built per ping from the nearest and farthest placed pixel, so the nadir gap
    between the two strips stays open. Pings with no placed pixel split the strip.
    """
    strips: list[Polygon] = []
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
        for run in _runs(has):
            if run.size < 2:
                continue
            ring = np.concatenate(
                [np.c_[ie[run], in_[run]], np.c_[oe[run], on[run]][::-1]]
            )
            polygon = shapely.make_valid(Polygon(ring))
            strips.append(polygon)
    if not strips:
        return MultiPolygon()
    merged = shapely.union_all(strips)
    return merged.simplify(simplify_m, preserve_topology=True) if simplify_m > 0 else merged


def _runs(mask: np.ndarray) -> list[np.ndarray]:
    """Index arrays of the consecutive True runs of ``mask``."""
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return []
    breaks = np.flatnonzero(np.diff(idx) > 1) + 1
    return np.split(idx, breaks)
