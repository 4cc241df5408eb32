"""Figures people would rather look at than read: waterfalls beside their truth, depth series."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402
from affine import Affine  # noqa: E402

from sssbathy.atomic import atomic_path  # noqa: E402
from sssbathy.products import uncertainty_from_confidence  # noqa: E402
from sssbathy.swath import Swath  # noqa: E402


def waterfall(swath: Swath) -> np.ndarray:
    """Both sides as one image: port far range on the left, starboard far range on the right."""
    return np.hstack([swath.port[:, ::-1], swath.starboard]).astype(np.float32)


def _display(image: np.ndarray) -> tuple[np.ndarray, float]:
    shown = np.sqrt(np.maximum(image, 0))
    return shown, float(np.percentile(shown, 99.5)) or 1.0


def plot_waterfall_truth(swath: Swath, truth: dict[str, np.ndarray], path: Path, pings: slice | None = None,
                         sparse: tuple[np.ndarray, np.ndarray] | None = None, title: str = "") -> None:
    """Waterfall, per-pixel truth depth and the validity codes side by side (and the sparse image if given)."""
    rows = pings or slice(None)
    depth = np.hstack([truth["port_depth_m"][:, ::-1], truth["starboard_depth_m"]])[rows]
    code = np.hstack([truth["port_code"][:, ::-1], truth["starboard_code"]])[rows]
    image, vmax = _display(waterfall(swath)[rows])
    r = swath.slant_range_m[0]
    extent = [-r, r, (rows.stop or swath.n_pings), rows.start or 0]
    panels = 4 if sparse is not None else 3
    fig, axes = plt.subplots(1, panels, figsize=(4.2 * panels, 6), sharey=True)
    axes[0].imshow(image, cmap="copper", vmax=vmax, aspect="auto", extent=extent)
    axes[0].set_title("waterfall (sqrt intensity)")
    shown = axes[1].imshow(np.where(code == 0, depth, np.nan), cmap="viridis_r", aspect="auto", extent=extent)
    fig.colorbar(shown, ax=axes[1], label="seabed depth (m)")
    axes[1].set_title("truth depth (seabed pixels)")
    colours = matplotlib.colors.ListedColormap(["#d9d9d9", "#4575b4", "#111111", "#ffffff"])
    axes[2].imshow(code, cmap=colours, vmin=-0.5, vmax=3.5, aspect="auto", extent=extent, interpolation="nearest")
    axes[2].set_title("grey seabed, blue water column,\nblack shadow, white none")
    if sparse is not None:
        sp = np.hstack([sparse[0][:, ::-1], sparse[1]])[rows]
        ys, xs = np.nonzero(sp > 0)
        axes[3].imshow(image, cmap="gray", vmax=vmax, aspect="auto", extent=extent, alpha=0.35)
        scatter_x = -r + (xs + 0.5) * (2 * r / sp.shape[1])
        dots = axes[3].scatter(scatter_x, (rows.start or 0) + ys, c=sp[ys, xs], s=4, cmap="plasma")
        fig.colorbar(dots, ax=axes[3], label="sparse depth below sonar (m)")
        axes[3].set_title("sparse-depth image")
    for ax in axes:
        ax.set_xlabel("slant range, port < 0 < starboard (m)")
    axes[0].set_ylabel("ping")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=90, format="png")
    plt.close(fig)


def plot_altitude_series(time_s: np.ndarray, series: dict[str, np.ndarray], path: Path, title: str) -> None:
    """Altitude (or depth) series against time, one line each, e.g. recorded vs bottom-tracked."""
    fig, axes = plt.subplots(2, 1, figsize=(10, 6), sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    t = time_s - time_s[0]
    names = list(series)
    for name in names:
        axes[0].plot(t, series[name], lw=1.0, label=name)
    axes[0].invert_yaxis()
    axes[0].set_ylabel("altitude (m)")
    axes[0].legend()
    for name in names[1:]:
        axes[1].plot(t, series[name] - series[names[0]], lw=0.8, label=f"{name} - {names[0]}")
    if len(names) >= 2:
        axes[1].axhline(0, color="grey", lw=0.5)
        axes[1].set_ylabel("difference (m)")
        axes[1].legend(fontsize=7)
    axes[1].set_xlabel("time since first ping (s)")
    fig.suptitle(title)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=90, format="png")
    plt.close(fig)


def _scale_bar(ax, extent_m: float) -> None:
    """A scale bar of a round length at the lower left of a map axis in metres."""
    nice = [1, 2, 5, 10, 20, 25, 50, 100, 200, 250, 500, 1000, 2000, 5000]
    length = max([n for n in nice if n <= extent_m / 4] or [nice[0]])
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    bx, by = x0 + 0.05 * (x1 - x0), y0 + 0.05 * (y1 - y0)
    ax.plot([bx, bx + length], [by, by], color="k", lw=3, solid_capstyle="butt")
    ax.text(bx + length / 2, by + 0.02 * (y1 - y0), f"{length} m", ha="center", va="bottom", fontsize=8)


def _north_arrow(ax) -> None:
    ax.annotate("N", xy=(0.95, 0.95), xytext=(0.95, 0.83), xycoords="axes fraction", ha="center", fontsize=10,
                arrowprops=dict(facecolor="k", width=2, headwidth=8, headlength=8))


def _extent(transform, shape) -> list[float]:
    rows, cols = shape
    return [transform.c, transform.c + cols * transform.a, transform.f + rows * transform.e, transform.f]


def hillshade(depth: np.ndarray, cell_m: float, azimuth_deg: float = 315.0, altitude_deg: float = 45.0) -> np.ndarray:
    """Hillshade (0-1) of a depth grid (positive down), NaN kept."""
    elevation = -np.nan_to_num(depth, nan=float(np.nanmean(depth)) if np.isfinite(depth).any() else 0.0)
    gy, gx = np.gradient(elevation, cell_m)
    slope = np.arctan(np.hypot(gx, gy))
    aspect = np.arctan2(-gx, gy)
    az, alt = np.radians(azimuth_deg), np.radians(altitude_deg)
    shade = np.sin(alt) * np.cos(slope) + np.cos(alt) * np.sin(slope) * np.cos(az - aspect)
    return np.where(np.isfinite(depth), np.clip(shade, 0, 1), np.nan)


def plot_evaluation(comparison, result: dict, path: Path, title: str = "") -> None:
    """Four panels like the paper's Fig. 9: estimate, truth, normalised confidence, absolute error."""
    c = comparison
    extent = _extent(c.transform, c.estimate.shape)
    both = np.isfinite(c.estimate) & np.isfinite(c.truth)
    lo, hi = np.nanpercentile(np.r_[c.estimate[both], c.truth[both]], [1, 99]) if both.any() else (0, 1)
    fig, axes = plt.subplots(1, 4, figsize=(18, 5), sharex=True, sharey=True)
    for ax, data, name in ((axes[0], c.estimate, "estimate"), (axes[1], np.where(np.isfinite(c.estimate), c.truth, np.nan), "truth (covered cells)")):
        shown = ax.imshow(data, extent=extent, cmap="viridis_r", vmin=lo, vmax=hi)
        ax.set_title(name)
    fig.colorbar(shown, ax=axes[:2], label="depth (m)", shrink=0.8)
    if c.confidence is not None:
        conf = c.confidence / np.nanmax(c.confidence)
        shown = axes[2].imshow(conf, extent=extent, cmap="magma", vmin=0, vmax=1)
        fig.colorbar(shown, ax=axes[2], label="confidence / max", shrink=0.8)
    axes[2].set_title("normalised confidence")
    error = np.abs(c.estimate - c.truth)
    shown = axes[3].imshow(error, extent=extent, cmap="inferno", vmin=0, vmax=float(np.nanpercentile(error, 99)) if both.any() else 1)
    fig.colorbar(shown, ax=axes[3], label="|error| (m)", shrink=0.8)
    axes[3].set_title(f"absolute error (MAE {result['mae_m']:.3f} m)")
    for ax in axes:
        _scale_bar(ax, extent[1] - extent[0])
    _north_arrow(axes[0])
    crs_name = c.crs.to_string() if hasattr(c.crs, "to_string") else str(c.crs)
    fig.suptitle(f"{title}  -  {crs_name}, cells {abs(c.transform.a):g} m")
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=80, format="png")
    plt.close(fig)


QUICKLOOK_MAX_CELLS = 2000
"""Cells on the longer side of the grid a quicklook draws: a panel is about 500 pixels wide, so a
larger grid is drawn from block means (which also bounds the memory of drawing a 10^8-cell grid)."""


def block_mean(values: np.ndarray, factor: int) -> np.ndarray:
    """Mean of the finite values in each ``factor x factor`` block (NaN for a block without any),
    band by band so that a large grid is never copied whole; the last blocks may be partial."""
    rows, cols = values.shape
    out = np.full((-(-rows // factor), -(-cols // factor)), np.nan, dtype=np.float32)
    padded_cols = out.shape[1] * factor
    for row in range(out.shape[0]):
        band = np.full((factor, padded_cols), np.nan)
        part = values[row * factor:(row + 1) * factor]
        band[: part.shape[0], :cols] = part
        blocks = band.reshape(factor, out.shape[1], factor)
        finite = np.isfinite(blocks)
        n = finite.sum(axis=(0, 2))
        total = np.where(finite, blocks, 0.0).sum(axis=(0, 2))
        out[row] = np.where(n > 0, total / np.maximum(n, 1), np.nan)
    return out


def plot_quicklook(grid, footprints: list, tracks: list, path: Path, title: str = "") -> None:
    """Hillshaded depth with a colour bar, the uncertainty map (metres), tracks and footprints, scale bar, north arrow.

    A grid of more than :data:`QUICKLOOK_MAX_CELLS` cells on a side is drawn from block means of
    its depth and confidence, at the block size (the depth panel's title says so).
    """
    factor = max(1, -(-max(grid.depth_m.shape) // QUICKLOOK_MAX_CELLS))
    if factor > 1:
        depth = block_mean(grid.depth_m, factor).astype(np.float64)
        sigma = uncertainty_from_confidence(block_mean(grid.confidence, factor))
    else:
        depth = grid.depth_m.astype(np.float64)
        sigma = grid.uncertainty_m
    cell_m = grid.resolution_m * factor
    extent = _extent(grid.transform @ Affine.scale(factor), depth.shape)
    fig, axes = plt.subplots(1, 2, figsize=(14, 6.5), sharex=True, sharey=True)
    axes[0].imshow(hillshade(depth, cell_m), extent=extent, cmap="gray", vmin=0, vmax=1)
    shown = axes[0].imshow(depth, extent=extent, cmap="viridis_r", alpha=0.65)
    fig.colorbar(shown, ax=axes[0], label="depth below surface (m)", shrink=0.8)
    axes[0].set_title("hillshaded depth" if factor == 1 else f"hillshaded depth ({cell_m:g} m block means)")
    finite = sigma[np.isfinite(sigma)]
    top = float(np.percentile(finite, 98)) if finite.size else 1.0
    shown = axes[1].imshow(sigma, extent=extent, cmap="magma_r", vmin=0.0, vmax=top)
    fig.colorbar(shown, ax=axes[1], label="one-sigma uncertainty (m)", shrink=0.8)
    axes[1].set_title("uncertainty (1 sigma)")
    for ax in axes:
        for geom in footprints:
            for poly in getattr(geom, "geoms", [geom]):
                if hasattr(poly, "exterior"):
                    x, y = poly.exterior.xy
                    ax.plot(x, y, color="white", lw=0.6, alpha=0.8)
        for line in tracks:
            x, y = line.xy
            ax.plot(x, y, color="red", lw=0.8)
        _scale_bar(ax, extent[1] - extent[0])
        ax.set_xlabel("easting (m)")
        ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(4))
        ax.ticklabel_format(useOffset=False, style="plain")
    axes[0].set_ylabel("northing (m)")
    _north_arrow(axes[0])
    fig.suptitle(f"{title}  -  {grid.crs.to_string()} ({grid.crs.name}), {grid.resolution_m:g} m cells; red: tracks, white: footprints")
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=80, format="png")
    plt.close(fig)
