"""``sssbathy init``: a commented pipeline for a user's own survey files, from what the files record.

The files (names, folders or glob patterns) are inspected without being processed: the format,
how the navigation is recorded, the sidescan channel pairs, the altitude, the layback, the ping
spacing. From that comes a chain a surveyor can run as it is (the reader options the files need,
the altimeter or, without one, the bottom tracker, the shipped network, a grid resolution, and
writers into one output folder), with a comment on every choice. What the files cannot say (the
CRS of projected navigation) is written as a placeholder that ``sssbathy validate`` refuses.
"""

from __future__ import annotations

import datetime as dt
import logging
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sssbathy.errors import SssbathyError
from sssbathy.formats import SUFFIXES
from sssbathy.readers.paths import expand

log = logging.getLogger(__name__)

NAV_CRS_PLACEHOLDER = "REPLACE-WITH-THE-NAVIGATION-CRS"
MIN_ALTITUDE_SHARE = 0.5  # a line with a valid altitude on fewer pings than this is treated as having none
RESOLUTIONS_M = (0.25, 0.5, 1.0, 2.0)


@dataclass
class LineFacts:
    """What one survey file records, as far as the pipeline's choices need it."""

    path: Path
    pings: int
    altitude_share: float
    ping_spacing_m: float
    max_range_m: float
    projected_nav: bool = False
    pairs_khz: list[float] = field(default_factory=list)
    layback_m: float = 0.0


@dataclass
class Inspection:
    """The files of a survey: those a reader can read, and those skipped with the reason."""

    lines: list[LineFacts] = field(default_factory=list)
    skipped: list[tuple[Path, str]] = field(default_factory=list)


def inspect(patterns: list[str], base_dir: Path) -> Inspection:
    """Inspect every file ``patterns`` match (folders stand for their files); unreadable ones are skipped."""
    matched = expand(patterns, base_dir, tuple(SUFFIXES))
    result = Inspection(skipped=[(p, "not a survey file sssbathy reads (.xtf, .npz)") for p in matched.skipped])
    for pattern in matched.unmatched:
        result.skipped.append((Path(pattern), "no .xtf or .npz file matches"))
    for path in matched.files:
        try:
            result.lines.append(_facts(path))
        except SssbathyError as error:
            result.skipped.append((path, str(error).removeprefix(f"{path}: ")))
    return result


def _facts(path: Path) -> LineFacts:
    if path.suffix.lower() == ".npz":
        from sssbathy.formats.npz import load_swath  # noqa: PLC0415 (each format only when one is met)

        swath = load_swath(path)
        return LineFacts(path, swath.n_pings, _altitude_share(swath.altitude_m), _spacing(swath.x, swath.y),
                         float(np.nanmax(swath.slant_range_m)))
    from sssbathy.formats.xtf import read_sonar  # noqa: PLC0415
    from sssbathy.formats.xtf_swath import NAV_UNITS_LONLAT, channel_khz, sidescan_pairs  # noqa: PLC0415

    sonar = read_sonar(path)
    pairs = sidescan_pairs(sonar)
    if not pairs:
        raise SssbathyError(f"{path}: no sidescan channels (port and starboard)")
    x, y = sonar.fields["SensorXcoordinate"], sonar.fields["SensorYcoordinate"]
    projected = sonar.header.NavUnits != NAV_UNITS_LONLAT
    spacing = _spacing(x, y) if projected else _spacing(*_lonlat_metres(x, y))
    ranges = [float(np.nanmax(np.asarray(c.slant_range))) for c in pairs[0] if len(c.slant_range)]
    return LineFacts(path, int(sonar.time_s.size), _altitude_share(sonar.fields["SensorPrimaryAltitude"]), spacing,
                     max(ranges) if ranges else float("nan"), projected, [channel_khz(p) for p, _ in pairs],
                     float(np.nanmax(np.abs(sonar.fields["Layback"]))) if sonar.fields["Layback"].size else 0.0)


def _altitude_share(altitude: np.ndarray) -> float:
    altitude = np.asarray(altitude, dtype=float)
    return float(np.mean(np.isfinite(altitude) & (altitude > 0))) if altitude.size else 0.0


def _spacing(x: np.ndarray, y: np.ndarray) -> float:
    steps = np.hypot(np.diff(x), np.diff(y))
    steps = steps[np.isfinite(steps) & (steps > 0)]
    return float(np.median(steps)) if steps.size else float("nan")


def _lonlat_metres(lon: np.ndarray, lat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Longitude / latitude in degrees as local metres (enough for a ping spacing)."""
    lat0 = np.radians(np.nanmedian(lat)) if np.isfinite(lat).any() else 0.0
    return np.radians(lon) * 6_371_000.0 * np.cos(lat0), np.radians(lat) * 6_371_000.0


def grid_resolution(lines: list[LineFacts]) -> float:
    """The finest of :data:`RESOLUTIONS_M` at least twice the median ping spacing (a cell sees two pings or more)."""
    spacing = np.nanmedian([line.ping_spacing_m for line in lines]) if lines else float("nan")
    if not np.isfinite(spacing):
        return 0.5
    return next((r for r in RESOLUTIONS_M if r >= 2 * spacing), RESOLUTIONS_M[-1])


def pipeline_text(inspection: Inspection, output: Path, out_dir: Path) -> str:
    """The commented pipeline YAML for the inspected lines, with paths relative to ``output``'s folder."""
    lines = inspection.lines
    if not lines:
        raise SssbathyError("no survey line to make a pipeline for")
    suffixes = {line.path.suffix.lower() for line in lines}
    if len(suffixes) > 1:
        raise SssbathyError(f"the files mix formats ({', '.join(sorted(suffixes))}); one pipeline reads one: "
                            "run init on each kind")
    base = output.absolute().parent
    rel = lambda path: Path(os.path.relpath(path.absolute(), base)).as_posix()  # noqa: E731
    reader = SUFFIXES[suffixes.pop()]
    n = len(lines)
    with_altitude = sum(line.altitude_share >= MIN_ALTITUDE_SHARE for line in lines)
    resolution = grid_resolution(lines)
    spacing = float(np.nanmedian([line.ping_spacing_m for line in lines]))
    out = rel(out_dir)
    doc = [
        f"# sssbathy pipeline written by `sssbathy init` on {dt.date.today().isoformat()} for {n} survey line(s).",
        "# Check it with `sssbathy validate` and run it with `sssbathy run` (add --out DIR to write elsewhere).",
        "# Relative paths are resolved against this file's folder.",
        "version: 1",
        "crs: auto                      # the survey's UTM zone; or an EPSG code, e.g. EPSG:32633",
        "reader:",
        f"  type: {reader}            # one file per survey line",
        "  options:",
        "    paths:",
        *[f"      - {rel(line.path)}" for line in lines],
    ]
    if reader == "readers.xtf":
        doc += _xtf_options(lines)
    doc += ["sparse_depth:"]
    if with_altitude == n:
        doc += ["  type: sparse.altimeter        # every line records an altitude (the depth under the track)",
                "  options: {sigma_m: 0.1}       # the altimeter's one-sigma uncertainty, metres"]
    elif with_altitude:
        doc += [f"  type: sparse.altimeter        # {with_altitude} of {n} lines record an altitude ...",
                "  options: {without_altimeter: bottom-track}  # ... the others are bottom-tracked in their waterfall"]
    else:
        doc += ["  type: sparse.nadir            # no line records an altitude: the seabed is bottom-tracked in the waterfall",
                "  # options: {beam_edge_depression_deg: 66}  # from `sssbathy calibrate-nadir` on a line with an altimeter"]
    doc += [
        "estimator:",
        "  type: estimators.fcn          # the shipped network; estimators.sparse_interp or estimators.flat are the baselines",
        "  options: {weights: builtin}",
        "survey_check: blend             # the network's map is checked against the lines' soundings (docs/network.md)",
        "# execution: {executor: processes, workers: 2}   # lines in worker processes, or on Dask (docs/pipeline.md)",
        "fuser:",
        "  type: fusers.weighted         # the 1/sigma^2-weighted mean of every estimate in a cell",
        "grid:",
        f"  resolution_m: {resolution:<17}# twice the median ping spacing ({spacing:.2f} m) or more",
        "writers:",
        "  - type: writers.geotiff",
        f"    options: {{depth_path: {out}/depth.tif, uncertainty_path: {out}/uncertainty.tif}}",
        "  - type: writers.coverage      # line footprints and tracks",
        f"    options: {{path: {out}/coverage.gpkg}}",
        "  - type: writers.soundings     # the soundings the map was made from",
        f"    options: {{path: {out}/soundings.gpkg}}",
        "  - type: writers.quicklook",
        f"    options: {{path: {out}/quicklook.png, title: \"{n} line(s), estimators.fcn\"}}",
    ]
    return "\n".join(doc) + "\n"


def _xtf_options(lines: list[LineFacts]) -> list[str]:
    """Comment-explained readers.xtf options for what the files record."""
    doc: list[str] = []
    projected = [line for line in lines if line.projected_nav]
    if projected:
        doc += [f"    nav_crs: {NAV_CRS_PLACEHOLDER}  # {len(projected)} file(s) record projected navigation "
                "(NavUnits 0), in a CRS the file does not name: give it, e.g. EPSG:32633"]
    else:
        doc += ["    # nav_crs: EPSG:4326          # the files record longitude / latitude (NavUnits 3)"]
    pairs = {tuple(round(f) if np.isfinite(f) else -1 for f in line.pairs_khz) for line in lines}
    if any(len(p) > 1 for p in pairs):
        listed = ", ".join(f"{f} kHz" for f in sorted({f for p in pairs for f in p if f > 0}))
        doc += [f"    frequency: high             # the files hold several sidescan pairs ({listed}); the higher "
                "resolves finer, 'low' reaches farther"]
    layback = max(line.layback_m for line in lines)
    if layback > 0:
        doc += [f"    layback: none               # a layback of up to {layback:.1f} m is recorded: 'recorded' if the "
                "positions are the ship's, not the towed sonar's"]
    return doc
