"""Line-to-line adjustment of the FCN's depths: does making overlapping lines agree help? (tried, not kept)

    python -m benchmarks.line_adjustment DIR/D1 DIR/D2 DIR/D3 [--node-pings 256 --cell-m 0.5 --prior-m 0.3 --smoothness 3]

DIR from `benchmarks/ablation.py --work`. Per pixel, much of the FCN's error on the hilly held-out
survey is low-order along a line: an offset and a tilt across track fitted with the truth to every
64 pings of each side take D1's per-pixel MAE from 0.426 to 0.180 m (``--oracle`` prints this).
This asks whether the survey itself gives such corrections, without the truth, the way a multibeam
crossline adjustment does. Each side of each line gets an offset and a tilt (per 50 m of ground
range) at nodes every ``--node-pings`` pings, linear in between, fitted by sparse least squares so
that (1) in every ``--cell-m`` cell seen by more than one line side the corrected depths agree,
each weighted by 1/sigma; (2) the corrected depth at every associated sounding matches it (sigma
0.05 m); (3) offsets and tilts stay small (``--prior-m``) and change smoothly from node to node
(``--smoothness``). All lines keep their altimeter (sparse.altimeter), the shipped ensemble.
Printed: the per-pixel MAE on seabed pixels, and the MAE of a 0.5 m confidence-weighted grid of the
pixels against the same grid of their per-pixel truth (a stand-in for the ablation's fused map),
before and after. Result in docs/network.md ("Making overlapping lines agree").
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sparse_matrix
from scipy.sparse.linalg import lsqr

from sssbathy.association import associate, concat_soundings
from sssbathy.estimators.fcn import FcnEstimator, FcnOptions
from sssbathy.formats.npz import load_swath
from sssbathy.geometry import ground_offsets, slant_ranges, to_map
from sssbathy.products import SparseDepth
from sssbathy.sim.simulate import load_truth
from sssbathy.sparse.altimeter import AltimeterOptions, AltimeterSource
from sssbathy.stages.base import RunContext

RANGE_UNIT_M = 50.0  # the tilt is per this much ground range
SOUNDING_SIGMA_M = 0.05


@dataclass
class Side:
    """One side of one line: its estimate, placement, truth and associated soundings."""

    depth: np.ndarray
    sigma: np.ndarray
    valid: np.ndarray
    x: np.ndarray
    y: np.ndarray
    g: np.ndarray  # ground range / RANGE_UNIT_M
    truth: np.ndarray
    seabed: np.ndarray
    sounding_mask: np.ndarray
    sounding_depth: np.ndarray
    first_node: int = 0
    nodes: int = 0


def estimate_sides(survey: Path) -> list[Side]:
    context = RunContext(crs=None, resolution_m=0.5)
    swaths = [load_swath(p) for p in sorted((survey / "lines").glob("*.npz"))]
    source = AltimeterSource(AltimeterOptions(), context)
    own = [source.soundings(s) for s in swaths]
    everything = concat_soundings(own)
    fcn = FcnEstimator(FcnOptions(), context)
    sides = []
    for swath, mine in zip(swaths, own):
        image = associate(swath, everything)
        estimate = fcn.estimate(swath, SparseDepth(mine, image))
        truth = load_truth(survey / "truth" / swath.source.name)
        r_s = slant_ranges(swath)
        for name, sign in (("port", -1.0), ("starboard", 1.0)):
            depth, sigma = getattr(estimate, f"{name}_depth_m"), getattr(estimate, f"{name}_sigma_m")
            along, across, valid = ground_offsets(swath, depth, r_s)
            valid &= np.isfinite(sigma) & (sigma > 0)
            east, north = to_map(swath, along, across, sign)
            sides.append(Side(depth, sigma, valid, east, north, across / RANGE_UNIT_M, truth[f"{name}_depth_m"],
                              truth[f"{name}_code"] == 0, getattr(image, f"{name}_mask") & valid,
                              swath.sensor_depth_m[:, None] + getattr(image, name)))
    return sides


def hat(side: Side, pings: np.ndarray, node_pings: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The two nodes around each ping and their linear weights."""
    t = pings / node_pings
    j = np.floor(t).astype(np.int64)
    w = t - j
    return side.first_node + j, 1.0 - w, side.first_node + j + 1, w


def correction(side: Side, params: np.ndarray, pings: np.ndarray, g: np.ndarray, node_pings: int) -> np.ndarray:
    j0, w0, j1, w1 = hat(side, pings, node_pings)
    return w0 * (params[2 * j0] + params[2 * j0 + 1] * g) + w1 * (params[2 * j1] + params[2 * j1 + 1] * g)


def fit(sides: list[Side], node_pings: int, cell_m: float, prior_m: float, smoothness: float) -> np.ndarray:
    """Offsets and tilts of every node (module docs), as [a0, b0, a1, b1, ...]."""
    total = 0
    for side in sides:
        side.first_node, side.nodes = total, side.depth.shape[0] // node_pings + 2
        total += side.nodes
    n_par = 2 * total
    # Overlap equations from every 2nd ping and 4th sample (plenty, and a quarter of the work).
    rows: list[tuple[int, np.ndarray, np.ndarray, np.ndarray]] = []  # (side, pings, samples, cell)
    x_min = min(float(np.nanmin(np.where(s.valid, s.x, np.inf))) for s in sides)
    y_min = min(float(np.nanmin(np.where(s.valid, s.y, np.inf))) for s in sides)
    picks = []
    for k, side in enumerate(sides):
        every = np.zeros_like(side.valid)
        every[::2, ::4] = True
        p, q = np.nonzero(side.valid & every)
        cell = (np.floor((side.x[p, q] - x_min) / cell_m).astype(np.int64) << 32) + np.floor((side.y[p, q] - y_min) / cell_m).astype(np.int64)
        picks.append((k, p, q, cell))
    cells = np.concatenate([c for *_, c in picks])
    owners = np.concatenate([np.full(c.size, k) for k, *_, c in picks])
    pairs = np.unique(np.c_[cells, owners], axis=0)
    shared_cells, seen_by = np.unique(pairs[:, 0], return_counts=True)
    shared_cells = shared_cells[seen_by >= 2]
    for k, p, q, cell in picks:
        keep = np.isin(cell, shared_cells)
        rows.append((k, p[keep], q[keep], np.searchsorted(shared_cells, cell[keep])))
    i_all, j_all, v_all, rhs = [], [], [], []
    row = 0

    def correction_terms(side: Side, r: np.ndarray, p: np.ndarray, g: np.ndarray, w: np.ndarray | float) -> None:
        """Rows ``r`` gain ``w`` x the correction at pings ``p``, ground ranges ``g`` (two nodes, offset and tilt)."""
        j0, w0, j1, w1 = hat(side, p, node_pings)
        for j, h in ((j0, w0), (j1, w1)):
            i_all.extend([r, r]); j_all.extend([2 * j, 2 * j + 1]); v_all.extend([w * h, w * h * g])
    for k, p, q, cell in rows:
        side = sides[k]
        w = 1.0 / side.sigma[p, q]
        g = side.g[p, q]
        r = row + np.arange(p.size)
        correction_terms(side, r, p, g, w)
        i_all.append(r); j_all.append(n_par + cell); v_all.append(-w)
        rhs.append(-w * side.depth[p, q])
        row += p.size
    for side in sides:
        p, q = np.nonzero(side.sounding_mask)
        r = row + np.arange(p.size)
        g = side.g[p, q]
        w = 1.0 / SOUNDING_SIGMA_M
        correction_terms(side, r, p, g, w)
        rhs.append(-w * (side.depth[p, q] - side.sounding_depth[p, q]))
        row += p.size
    r = row + np.arange(n_par)
    i_all.append(r); j_all.append(np.arange(n_par)); v_all.append(np.full(n_par, 1.0 / prior_m)); rhs.append(np.zeros(n_par))
    row += n_par
    for side in sides:
        j = side.first_node + np.arange(side.nodes - 1)
        for c in (0, 1):
            r = row + np.arange(j.size)
            i_all += [r, r]; j_all += [2 * j + c, 2 * (j + 1) + c]
            v_all += [np.full(j.size, smoothness / prior_m), np.full(j.size, -smoothness / prior_m)]
            rhs.append(np.zeros(j.size))
            row += j.size
    a = sparse_matrix.csr_matrix((np.concatenate(v_all), (np.concatenate(i_all), np.concatenate(j_all))),
                                 shape=(row, n_par + shared_cells.size))
    return lsqr(a, np.concatenate(rhs), atol=1e-8, btol=1e-8, iter_lim=3000)[0][:n_par]


def scores(sides: list[Side], params: np.ndarray | None, node_pings: int, grid_m: float = 0.5) -> tuple[float, float]:
    """Per-pixel MAE and the MAE of the confidence-weighted grid, seabed pixels only."""
    parts = []
    for side in sides:
        p, q = np.nonzero(side.valid & side.seabed)
        d = side.depth[p, q].astype(np.float64)
        if params is not None:
            d = d + correction(side, params, p, side.g[p, q], node_pings)
        parts.append((side.x[p, q], side.y[p, q], d, 1.0 / side.sigma[p, q].astype(np.float64) ** 2, side.truth[p, q]))
    x, y, d, w, t = (np.concatenate(items) for items in zip(*parts))
    key = (np.floor(x / grid_m).astype(np.int64) << 32) + np.floor(y / grid_m).astype(np.int64)
    _, cell = np.unique(key, return_inverse=True)
    fused = np.bincount(cell, w * d) / np.bincount(cell, w)
    truth = np.bincount(cell, t) / np.bincount(cell)
    return float(np.abs(d - t).mean()), float(np.abs(fused - truth).mean())


def oracle(sides: list[Side], block: int = 64) -> float:
    """Per-pixel MAE once an offset and tilt per ``block`` pings and side are fitted to the true error."""
    errors = []
    for side in sides:
        e = side.depth - side.truth
        ok = side.valid & side.seabed
        for b0 in range(0, e.shape[0], block):
            m = ok[b0 : b0 + block]
            ee, gg = e[b0 : b0 + block][m], side.g[b0 : b0 + block][m]
            if ee.size >= 10:
                coeff = np.polyfit(gg, ee, 1)
                ee = ee - np.polyval(coeff, gg)
            errors.append(ee)
    return float(np.abs(np.concatenate(errors)).mean())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("surveys", nargs="+", type=Path, help="simulated survey folders (lines/, truth/)")
    parser.add_argument("--node-pings", type=int, default=256)
    parser.add_argument("--cell-m", type=float, default=0.5)
    parser.add_argument("--prior-m", type=float, default=0.3)
    parser.add_argument("--smoothness", type=float, default=3.0)
    parser.add_argument("--oracle", action="store_true", help="also the per-pixel MAE with offsets and tilts fitted to the truth")
    args = parser.parse_args()
    print(f"node {args.node_pings} pings, cell {args.cell_m} m, prior {args.prior_m} m, smoothness {args.smoothness}")
    print("| survey | per-pixel MAE before | after | gridded MAE before | after |" + (" per-pixel, fitted to the truth |" if args.oracle else ""))
    print("| --- | --- | --- | --- | --- |" + (" --- |" if args.oracle else ""))
    started = time.perf_counter()
    for survey in args.surveys:
        sides = estimate_sides(survey)
        params = fit(sides, args.node_pings, args.cell_m, args.prior_m, args.smoothness)
        before, after = scores(sides, None, args.node_pings), scores(sides, params, args.node_pings)
        extra = f" {oracle(sides):.3f} |" if args.oracle else ""
        print(f"| {survey.name} | {before[0]:.3f} | {after[0]:.3f} | {before[1]:.3f} | {after[1]:.3f} |{extra}", flush=True)
    print(f"\ndone in {(time.perf_counter() - started) / 60:.1f} min")


if __name__ == "__main__":
    main()
