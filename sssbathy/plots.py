"""Figures people would rather look at than read: waterfalls beside their truth, depth series."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from sssbathy.atomic import atomic_path  # noqa: E402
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
