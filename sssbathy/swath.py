"""The canonical in-memory survey line: one :class:`Swath` per sidescan line, whatever the file format.

Conventions (the same for every reader):

- ``port`` and ``starboard`` are ``(pings, samples)`` arrays stored **nadir first**: column 0 is the
  first sample after transmit, the last column is the far range.
- Navigation ``x``/``y`` are in ``crs`` (a pyproj CRS). Readers return swaths in the navigation CRS
  of the file; the pipeline converts them with :meth:`Swath.to_crs` to the output CRS, after which
  ``x`` is easting and ``y`` northing in metres.
- Angles are degrees: heading clockwise from north, pitch positive nose up, roll positive
  starboard down.
- ``sound_speed_mps`` is the real (two-way travel) sound speed, ~1500 m/s; sample ``i`` of ping ``k``
  lies at slant range ``(i + 0.5) * sample_spacing_m[k]``.
- Missing values are NaN (an altitude of 0 in a file means "no altitude").
"""

from __future__ import annotations

import logging
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from pyproj import CRS, Transformer

from sssbathy.errors import DataFileError
from sssbathy.intensity import centred_windows

log = logging.getLogger(__name__)

NO_FIX_SHARE_TO_WARN = 0.01
"""Pings without a navigation fix (zero position) are routine at the start of a recording: a reader
that drops up to this share of a line's pings for that says so at info level (it is in ``sssbathy
info`` and the run summary), more is a warning."""


DEFAULT_MAX_LINE_GB = 4.0
"""The most memory (GB) a reader lets one line's samples take by default (the readers' ``max_line_gb``):
two channels of 16,384 samples at 10 Hz for 3.4 hours. The line phase holds a few times that."""


def check_line_size(path: Path, n_bytes: float, max_gb: float | None, what: str) -> None:
    """DataFileError when ``what`` of ``path`` would take more than ``max_gb`` GB (None: no bound),
    before it is allocated."""
    if max_gb is not None and n_bytes > max_gb * 1e9:
        raise DataFileError(f"{path}: {what} would take {n_bytes / 1e9:.3g} GB of memory, more than the reader's "
                            f"max_line_gb ({max_gb:g} GB); split the line, or raise max_line_gb where the memory is there")


def dropped_log_level(dropped: int, n_pings: int) -> int:
    """The logging level for a reader that dropped ``dropped`` of ``n_pings`` pings for having no
    navigation fix."""
    return logging.WARNING if dropped > NO_FIX_SHARE_TO_WARN * n_pings else logging.INFO


def describe_dropped(dropped_pings: dict[str, int]) -> str:
    """``{"zero navigation": 2}`` as ``"2 with zero navigation"``, reasons joined by ``; ``."""
    return "; ".join(f"{count} with {reason}" for reason, count in dropped_pings.items())


PER_PING_FIELDS = (
    "time_s",
    "x",
    "y",
    "heading_deg",
    "pitch_deg",
    "roll_deg",
    "sensor_depth_m",
    "altitude_m",
    "sound_speed_mps",
    "slant_range_m",
)


@dataclass
class Swath:
    """One survey line: both sidescan channels plus per-ping navigation and sonar settings.

    Attributes:
        source: file the line was read from.
        port: port intensities, ``(pings, samples)``, nadir first.
        starboard: starboard intensities, ``(pings, samples)``, nadir first.
        time_s: ping times, seconds since 1970-01-01 UTC.
        x, y: sensor position in ``crs`` (degrees for geographic CRSs, metres otherwise).
        heading_deg, pitch_deg, roll_deg: sensor attitude in degrees.
        sensor_depth_m: sensor depth below the water surface, metres (0 for a hull-mounted sonar).
        altitude_m: sensor altitude above the seabed, metres; NaN where the altimeter had no value.
        sound_speed_mps: sound speed used for ranging, m/s.
        slant_range_m: recorded slant range of each ping, metres.
        crs: CRS of ``x``/``y``.
        frequency_hz: centre frequency of the channels, Hz (0 if unknown).
        extra: reader-specific per-ping arrays (e.g. DVL ranges), carried along untouched.
        dropped_pings: pings the reader read but could not use, as reason -> count (e.g. zero
            navigation before a GPS fix); shown by ``sssbathy info`` and the run summary.
        source_sha256: hex sha256 of the bytes of ``source`` as the reader read them ("" when the
            reader does not say): what the run's work folder names the line's entries by, so that
            the file need not be opened a second time to checksum it.
    """

    source: Path
    port: np.ndarray
    starboard: np.ndarray
    time_s: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading_deg: np.ndarray
    pitch_deg: np.ndarray
    roll_deg: np.ndarray
    sensor_depth_m: np.ndarray
    altitude_m: np.ndarray
    sound_speed_mps: np.ndarray
    slant_range_m: np.ndarray
    crs: CRS
    frequency_hz: float = 0.0
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    dropped_pings: dict[str, int] = field(default_factory=dict)
    source_sha256: str = ""

    def __post_init__(self) -> None:
        n = self.port.shape[0]
        if self.port.ndim != 2 or self.starboard.shape != self.port.shape:
            raise ValueError(
                f"port {self.port.shape} and starboard {self.starboard.shape} must be equal 2-D arrays"
            )
        for side in (self.port, self.starboard):
            if side.dtype.kind not in "biuf":
                raise ValueError(f"sidescan samples of {side.dtype}, not numbers")
        for name in PER_PING_FIELDS:
            raw = np.asarray(getattr(self, name))
            if raw.dtype.kind not in "biuf":  # text, complex or objects: no number a ping can be placed with
                raise ValueError(f"{name} holds {raw.dtype} values, not numbers")
            value = raw.astype(np.float64)
            if value.shape != (n,):
                raise ValueError(f"{name} has shape {value.shape}, expected ({n},)")
            setattr(self, name, value)

    @property
    def n_pings(self) -> int:
        """Number of pings in the line."""
        return int(self.port.shape[0])

    @property
    def n_samples(self) -> int:
        """Number of samples per side."""
        return int(self.port.shape[1])

    @property
    def sample_spacing_m(self) -> np.ndarray:
        """Slant-range distance between two samples of each ping, metres."""
        return self.slant_range_m / self.n_samples

    @property
    def duration_s(self) -> float:
        """Time between the first and the last ping, seconds."""
        return float(self.time_s[-1] - self.time_s[0]) if self.n_pings > 1 else 0.0

    def subset(self, pings: np.ndarray) -> Swath:
        """Return a new swath holding only the selected pings (boolean mask or index array)."""
        kwargs = {name: getattr(self, name)[pings] for name in PER_PING_FIELDS}
        extra = {key: value[pings] for key, value in self.extra.items()}
        return replace(self, port=self.port[pings], starboard=self.starboard[pings], extra=extra, **kwargs)

    def to_crs(self, crs: CRS) -> Swath:
        """Return the swath with navigation transformed to ``crs`` (a no-op when already there).

        Headings are true headings in a geographic CRS and grid headings in a projected one;
        they are converted by the local meridian convergence (grid north and true north differ
        by up to a few degrees at the edge of a UTM zone, which would swing a 50 m swath by
        metres).
        """
        target = CRS.from_user_input(crs)
        if target == self.crs:
            return self
        transformer = Transformer.from_crs(self.crs, target, always_xy=True)
        x, y = (np.asarray(v, dtype=np.float64) for v in transformer.transform(self.x, self.y))
        true_heading = self.heading_deg - _grid_bearing_of_true_north(self.x, self.y, self.crs)
        heading = true_heading + _grid_bearing_of_true_north(x, y, target)
        return replace(self, x=x, y=y, heading_deg=np.mod(heading, 360.0), crs=target)


def _grid_bearing_of_true_north(x: np.ndarray, y: np.ndarray, crs: CRS) -> np.ndarray:
    """Bearing (degrees clockwise from grid north) of true north at positions given in ``crs``."""
    if crs.is_geographic:
        return np.zeros_like(np.asarray(x, dtype=np.float64))
    to_lonlat = Transformer.from_crs(crs, crs.geodetic_crs, always_xy=True)
    lon, lat = to_lonlat.transform(x, y)
    to_grid = Transformer.from_crs(crs.geodetic_crs, crs, always_xy=True)
    x0, y0 = to_grid.transform(lon, lat)
    x1, y1 = to_grid.transform(lon, np.asarray(lat) + 1e-4)
    return np.degrees(np.arctan2(np.asarray(x1) - x0, np.asarray(y1) - y0))


def interpolate_held_positions(time_s: np.ndarray, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Replace positions a navigation system held over several pings by interpolation in time.

    Sonars often ping faster than navigation updates, so the same fix is written into several
    consecutive pings; placed as recorded, those pings stack on one spot and leave stripes of
    empty cells between fixes. Each fix is taken to be valid at the first ping that carries it,
    and the pings in between are interpolated linearly between fixes. Returns new x, y and the
    number of pings whose position changed.
    """
    if x.size < 3:
        return x.copy(), y.copy(), 0
    new_fix = np.r_[True, (np.diff(x) != 0) | (np.diff(y) != 0)]
    fix_idx = np.flatnonzero(new_fix)
    if fix_idx.size < 2 or fix_idx.size == x.size:
        return x.copy(), y.copy(), 0
    # Pings after the last fix keep it: there is nothing to interpolate towards.
    held = ~new_fix & (np.arange(x.size) < fix_idx[-1])
    xi, yi = x.copy(), y.copy()
    xi[held] = np.interp(time_s[held], time_s[fix_idx], x[fix_idx])
    yi[held] = np.interp(time_s[held], time_s[fix_idx], y[fix_idx])
    return xi, yi, int(held.sum())


# Per-ping values a ping cannot be placed without: it is dropped (and counted) when one is not
# finite or outside what any sonar records (a corrupt field that still parses as a number).
NEEDED_FINITE = ("time_s", "x", "y", "heading_deg", "pitch_deg", "sensor_depth_m", "slant_range_m", "sound_speed_mps")
PHYSICAL_RANGES: dict[str, tuple[float, float, str]] = {
    "heading_deg": (-720.0, 720.0, "beyond +-720 deg"),
    "pitch_deg": (-90.0, 90.0, "beyond +-90 deg"),
    "roll_deg": (-90.0, 90.0, "beyond +-90 deg"),
    "sensor_depth_m": (-100.0, 12_000.0, "outside -100 to 12,000 m"),
    "slant_range_m": (0.0, 5_000.0, "not positive or over 5,000 m"),
    "sound_speed_mps": (1_300.0, 1_800.0, "outside 1,300-1,800 m/s"),
}
# An altitude outside this is no altitude (the field's "none" value, or corrupt): NaN, counted.
ALTITUDE_RANGE_M = (0.0, 12_000.0)


def drop_unusable_pings(swath: Swath, path: Path) -> Swath:
    """``swath`` without the pings whose position, time, attitude, depth, range or sound speed is not
    finite or not physical (``PHYSICAL_RANGES``), with their count per reason logged and added to
    ``dropped_pings``, altitudes outside ``ALTITUDE_RANGE_M`` made NaN (counted), and in time order;
    DataFileError when no ping is left. Every reader's swath passes through this, so that a line
    reads the same from its file as from the npz working copy the survey phase keeps of it."""
    keep = np.ones(swath.n_pings, bool)
    reasons: dict[str, int] = {}
    for name in NEEDED_FINITE:
        bad = keep & ~np.isfinite(getattr(swath, name))  # each dropped ping counted once, for its first reason
        if bad.any():
            reasons[f"{name} not finite"] = int(bad.sum())
            keep &= ~bad
    with np.errstate(invalid="ignore"):
        for name, (low, high, what) in PHYSICAL_RANGES.items():
            value = getattr(swath, name)
            bad = keep & np.isfinite(value) & ~((value >= low) & (value <= high))
            if name == "slant_range_m":
                bad |= keep & ~(value > 0)
            if bad.any():
                reasons[f"{name} {what}"] = int(bad.sum())
                keep &= ~bad
    if not keep.any():
        raise DataFileError(f"{path}: no usable ping ({describe_dropped(reasons)})")
    if not keep.all():
        dropped = int((~keep).sum())
        log.log(dropped_log_level(dropped, swath.n_pings), "%s: dropped %d of %d pings: %s", path, dropped, swath.n_pings,
                describe_dropped(reasons))
        earlier = dict(swath.dropped_pings)  # what the reader dropped before: both counts are kept
        swath = swath.subset(keep)
        swath.dropped_pings = {**earlier, **reasons}
    low, high = ALTITUDE_RANGE_M
    with np.errstate(invalid="ignore"):
        odd = np.isfinite(swath.altitude_m) & ~((swath.altitude_m >= low) & (swath.altitude_m <= high))
    if odd.any():
        log.warning("%s: %d altitudes outside %g-%g m taken as not recorded", path, int(odd.sum()), low, high)
        swath.altitude_m = np.where(odd, np.nan, swath.altitude_m)
    if np.any(np.diff(swath.time_s) < 0):  # geometry and association assume pings in time order
        log.warning("%s: pings out of time order; sorted by time", path)
        swath = swath.subset(np.argsort(swath.time_s, kind="stable"))
    return swath


# No sidescan platform moves faster (about 100 knots); a ping further from its neighbours' track
# than that allows, plus POSITION_SLACK_M of navigation noise, has a corrupt position.
MAX_PLATFORM_SPEED_MPS = 50.0
POSITION_SLACK_M = 50.0
POSITION_WINDOW_PINGS = 9


def drop_position_jumps(swath: Swath, path: Path) -> Swath:
    """``swath`` (in a projected CRS) without the pings whose position jumps away from the track of the
    pings around them (a corrupt coordinate), counted in ``dropped_pings``; unchanged in a geographic CRS.

    The track is the running median of the positions over ``POSITION_WINDOW_PINGS`` pings; a ping
    further from it than a platform at ``MAX_PLATFORM_SPEED_MPS`` gets over the window's duration,
    plus ``POSITION_SLACK_M``, is dropped. Such a ping would otherwise stretch the grid over
    kilometres of empty cells.
    """
    n = swath.n_pings
    if n < 3 or swath.crs.is_geographic:
        return swath
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        track_x = np.nanmedian(centred_windows(swath.x, POSITION_WINDOW_PINGS), axis=1)
        track_y = np.nanmedian(centred_windows(swath.y, POSITION_WINDOW_PINGS), axis=1)
        times = centred_windows(swath.time_s, POSITION_WINDOW_PINGS)
        span = np.nanmax(times, axis=1) - np.nanmin(times, axis=1)
    allowed = POSITION_SLACK_M + MAX_PLATFORM_SPEED_MPS * span
    jump = np.hypot(swath.x - track_x, swath.y - track_y) > allowed
    if not jump.any():
        return swath
    if jump.all():
        raise DataFileError(f"{path}: no ping has a position on a track (every one jumps from its neighbours)")
    log.warning("%s: dropped %d of %d pings whose position jumps away from the track (corrupt navigation)",
                path, int(jump.sum()), n)
    earlier = dict(swath.dropped_pings)
    swath = swath.subset(~jump)
    swath.dropped_pings = {**earlier, "position jumping away from the track": int(jump.sum())}
    return swath
