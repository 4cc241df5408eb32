"""Summarising a survey file for ``sssbathy info``: typed facts with their units, and their text table."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from pyproj import Transformer

from sssbathy.errors import DataFileError
from sssbathy.file_checks import input_file_problem, shown as shown_path
from sssbathy.formats import read_options
from sssbathy.formats.npz import load_swath
from sssbathy.formats.xtf import read_sonar
from sssbathy.formats.xtf_swath import XtfReadOptions, XtfToSwath, channel_khz, sidescan_pairs
from sssbathy.swath import Swath, describe_dropped
from sssbathy.timestamps import iso_utc


def _range(values: np.ndarray, digits: int = 2) -> dict[str, float] | None:
    finite = np.asarray(values, dtype=float)
    finite = finite[np.isfinite(finite)]
    if finite.size == 0:
        return None
    return {"min": round(float(finite.min()), digits), "max": round(float(finite.max()), digits)}


def describe(swath: Swath) -> dict[str, Any]:
    """Key facts of a swath as typed values; keys carry their unit (``_m``, ``_deg``, ``_s``...).

    Ranges are ``{"min": ..., "max": ...}`` (None where nothing is recorded); :func:`as_text` shows them.
    """
    to_lonlat = Transformer.from_crs(swath.crs, swath.crs.geodetic_crs, always_xy=True)
    lon, lat = (np.asarray(v) for v in to_lonlat.transform(swath.x, swath.y))
    return {
        "file": str(swath.source),
        "pings": swath.n_pings,
        "dropped_pings": dict(swath.dropped_pings),
        "samples_per_side": swath.n_samples,
        "sample_type": str(swath.port.dtype),
        "slant_range_m": _range(swath.slant_range_m),
        "sample_spacing_m": _range(swath.sample_spacing_m, 4),
        "sound_speed_mps": _range(swath.sound_speed_mps, 1),
        "frequency_khz": round(swath.frequency_hz / 1000, 1) if swath.frequency_hz else None,
        "start_utc": iso_utc(swath.time_s[0]),
        "end_utc": iso_utc(swath.time_s[-1]),
        "duration_s": round(swath.duration_s, 1),
        "navigation_crs": swath.crs.to_string(),
        "longitude_deg": _range(lon, 6),
        "latitude_deg": _range(lat, 6),
        "sensor_depth_m": _range(swath.sensor_depth_m),
        "altitude_m": _range(swath.altitude_m),
        "water_depth_m": _range(swath.sensor_depth_m + swath.altitude_m),
        "heading_deg": _range(swath.heading_deg, 1),
        **first_return_summary(swath),
    }


LABELS = {
    "file": ("file", ""), "pings": ("pings", ""), "dropped_pings": ("pings dropped by the reader", ""),
    "samples_per_side": ("samples per side", ""),
    "sample_type": ("sample type", ""), "slant_range_m": ("slant range", "m"), "sample_spacing_m": ("sample spacing", "m"),
    "sound_speed_mps": ("sound speed", "m/s"), "frequency_khz": ("frequency", "kHz"), "start_utc": ("start", ""),
    "end_utc": ("end", ""), "duration_s": ("duration", "s"), "navigation_crs": ("navigation crs", ""),
    "longitude_deg": ("longitude", "deg"), "latitude_deg": ("latitude", "deg"), "sensor_depth_m": ("sensor depth", "m"),
    "altitude_m": ("altitude", "m"), "water_depth_m": ("water depth", "m"), "heading_deg": ("heading", "deg"),
    "surface_echo_from_m": ("surface echo from (slant range = sensor depth)", "m"),
    "first_return_m": ("first return (sparse.nadir)", "m"),
    "surface_echo_in_front_share": ("surface echo in front of the seabed", "% of pings"),
    "surface_echo_findings": ("surface echo found", ""),
    "sidescan_pairs": ("sidescan pairs", ""), "time_delay_ms": ("time delay", "ms"),
    "recorded_layback_m": ("recorded layback", "m"),
}
"""Key -> (label, unit) for the text table of :func:`as_text`."""


def as_text(summary: dict[str, Any]) -> list[str]:
    """The summary as aligned ``label  value unit`` lines."""
    rows = []
    for key, value in summary.items():
        label, unit = LABELS.get(key, (key, ""))
        if isinstance(value, dict) and set(value) == {"min", "max"}:
            shown = f"{value['min']} - {value['max']} {unit}".rstrip()
        elif value is None:
            shown = "not recorded"
        elif key == "dropped_pings":
            shown = describe_dropped(value) or "none"
        elif key == "surface_echo_in_front_share":
            shown = f"{100 * value:.0f} {unit}"
        elif key == "sidescan_pairs":
            shown = ", ".join((f"{p['frequency_khz']:.0f} kHz" if p["frequency_khz"] is not None else "unknown frequency")
                              + f" (channels {p['port_channel']}/{p['starboard_channel']})" for p in value)
        else:
            shown = f"{value} {unit}".rstrip()
        rows.append((label, shown))
    width = max(len(label) for label, _ in rows)
    return [f"{label:<{width}}  {shown}" for label, shown in rows]


def first_return_summary(swath: Swath) -> dict[str, Any]:
    """Where the sea-surface echo must be (the recorded sensor depth) beside the first return the
    default bottom tracker finds, and whether the first lies in front of the second: the case where
    the surface echo can be taken for the seabed (docs/sparse.md, "The sea-surface echo")."""
    from sssbathy.sparse.bottom_track import TrackerSettings, surface_range_m, track_bottom

    settings = TrackerSettings()
    track = track_bottom(swath, settings)
    depth = surface_range_m(swath, settings)
    first = track.first_return_m
    summary: dict[str, Any] = {"surface_echo_from_m": _range(depth), "first_return_m": _range(first)}
    both = np.isfinite(depth) & np.isfinite(first)
    if both.any():
        before = float(np.mean(depth[both] < first[both]))
        summary["surface_echo_in_front_share"] = round(before, 3)
        if before > 0:
            summary["surface_echo_findings"] = "; ".join(f"{side}: {finding.describe()}" for side, finding in track.surface.items())
    return summary


def describe_file(path: Path, **options: Any) -> dict[str, Any]:
    """Summary of the survey file at ``path``, read with reader ``options`` (for XTF, with every
    sidescan channel pair it holds, its time delay and recorded layback)."""
    problem = input_file_problem(path)
    if problem is not None:
        raise DataFileError(f"{shown_path(path)}: {problem}")
    validated = read_options(path, **options)
    if not isinstance(validated, XtfReadOptions):  # the options and the file checked above: no second time
        return describe(load_swath(path, validated.max_line_gb))  # type: ignore[attr-defined]
    # Parsed once, for the swath and for what only the file's channels tell.
    sonar = read_sonar(path, validated.max_line_gb)
    summary = describe(XtfToSwath(validated).to_swath(sonar))
    pairs = sidescan_pairs(sonar)
    summary["sidescan_pairs"] = [{"frequency_khz": round(channel_khz(port), 1) if np.isfinite(channel_khz(port)) else None,
                                  "port_channel": port.index, "starboard_channel": starboard.index}
                                 for port, starboard in pairs]
    # What decides the readers.xtf options time delay and layback: read as recorded.
    delays = np.concatenate([np.asarray(c.time_delay) for pair in pairs for c in pair]) * 1e3
    summary["time_delay_ms"] = _range(delays, 1)
    summary["recorded_layback_m"] = _range(sonar.fields["Layback"], 1)
    return summary
