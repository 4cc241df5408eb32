"""Reading any supported survey file by its suffix, and summarising it for ``sssbathy info``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from pyproj import Transformer

from sssbathy.errors import DataFileError
from sssbathy.formats.npz import load_swath
from sssbathy.timestamps import iso_utc
from sssbathy.formats.xtf import read_sonar
from sssbathy.readers.xtf import XtfOptions, XtfReader, channel_khz, sidescan_pairs
from sssbathy.stages.base import RunContext
from sssbathy.swath import Swath


def read_any(path: Path, nav_crs: str | None = None) -> Swath:
    """Read ``path`` as XTF (``.xtf``) or sssbathy npz (``.npz``), with default reader options."""
    if not path.is_file():
        raise DataFileError(f"{path}: file not found")
    suffix = path.suffix.lower()
    if suffix == ".xtf":
        return _xtf_reader(path, nav_crs).read(path)
    if suffix == ".npz":
        return load_swath(path)
    raise DataFileError(f"{path}: unknown survey file type {suffix!r} (expected .xtf or .npz)")


def _xtf_reader(path: Path, nav_crs: str | None) -> XtfReader:
    return XtfReader(XtfOptions(paths=[str(path)], nav_crs=nav_crs), RunContext(crs=None, resolution_m=1.0))


def _span(values: np.ndarray, unit: str, digits: int = 2) -> str:
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return "none"
    return f"{finite.min():.{digits}f} - {finite.max():.{digits}f} {unit}"


def describe(swath: Swath) -> dict[str, Any]:
    """Key facts of a swath as display strings."""
    to_lonlat = Transformer.from_crs(swath.crs, swath.crs.geodetic_crs, always_xy=True)
    lon, lat = (np.asarray(v) for v in to_lonlat.transform(swath.x, swath.y))
    return {
        "file": str(swath.source),
        "pings": swath.n_pings,
        "channels": "port, starboard",
        "samples per side": swath.n_samples,
        "sample type": str(swath.port.dtype),
        "slant range": _span(swath.slant_range_m, "m"),
        "sample spacing": _span(swath.sample_spacing_m, "m", 4),
        "sound speed": _span(swath.sound_speed_mps, "m/s", 1),
        "frequency": f"{swath.frequency_hz / 1000:.0f} kHz" if swath.frequency_hz else "unknown",
        "time span": f"{iso_utc(swath.time_s[0])} to {iso_utc(swath.time_s[-1])} ({swath.duration_s:.1f} s)",
        "navigation crs": swath.crs.to_string(),
        "longitude": _span(lon, "deg", 6),
        "latitude": _span(lat, "deg", 6),
        "sensor depth": _span(swath.sensor_depth_m, "m"),
        "altitude": _span(swath.altitude_m, "m"),
        "water depth": _span(swath.sensor_depth_m + swath.altitude_m, "m"),
        "heading": _span(swath.heading_deg, "deg", 1),
        **first_return_summary(swath),
    }


def first_return_summary(swath: Swath) -> dict[str, str]:
    """Where the sea-surface echo must be (the recorded sensor depth) beside the first return the
    default bottom tracker finds, and whether the first lies in front of the second: the case where
    the surface echo can be taken for the seabed (docs/sparse.md, "The sea-surface echo")."""
    from sssbathy.sparse.bottom_track import TrackerSettings, surface_range_m, track_bottom

    settings = TrackerSettings()
    track = track_bottom(swath, settings)
    depth = surface_range_m(swath, settings)
    first = track.first_return_m
    summary = {"surface echo from": _span(depth, "m") + (" (slant range = recorded sensor depth)" if np.isfinite(depth).any() else
                                                         " (no sensor depth recorded)"),
               "first return (sparse.nadir)": _span(first, "m")}
    both = np.isfinite(depth) & np.isfinite(first)
    if both.any():
        before = float(np.mean(depth[both] < first[both]))
        findings = "; ".join(f"{side}: {finding.describe()}" for side, finding in track.surface.items())
        summary["surface echo in front of the seabed"] = f"{100 * before:.0f} % of pings" + (f" ({findings})" if before > 0 else "")
    return summary


def describe_file(path: Path, nav_crs: str | None = None) -> dict[str, Any]:
    """Summary of the survey file at ``path`` (for XTF, with every sidescan channel pair it holds)."""
    if not (path.is_file() and path.suffix.lower() == ".xtf"):
        return describe(read_any(path, nav_crs=nav_crs))
    # Parsed once, for the swath and for what only the file's channels tell.
    sonar = read_sonar(path)
    summary = describe(_xtf_reader(path, nav_crs).to_swath(sonar))
    pairs = sidescan_pairs(sonar)
    summary["sidescan pairs"] = ", ".join(
        (f"{channel_khz(port):.0f} kHz" if np.isfinite(channel_khz(port)) else "unknown frequency")
        + f" (channels {port.index}/{starboard.index})" for port, starboard in pairs)
    # What decides the readers.xtf options time delay and layback: read as recorded.
    delays = np.concatenate([np.asarray(c.time_delay) for pair in pairs for c in pair]) * 1e3
    summary["time delay"] = _span(delays, "ms", 1)
    summary["recorded layback"] = _span(sonar.fields["Layback"], "m", 1)
    return summary
