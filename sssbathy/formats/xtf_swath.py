"""XTF sonar pings (:mod:`sssbathy.formats.xtf`) to a canonical :class:`~sssbathy.swath.Swath`, with the reading options.

The library half of ``readers.xtf``: :func:`read_xtf_swath` is what the stage, ``sssbathy info``,
``convert``, ``dataset`` and ``calibrate-nadir`` read a file with (through
:func:`sssbathy.formats.read_swath`).
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import Field
from pyproj import CRS

from sssbathy.crs import parse_crs
from sssbathy.errors import ConfigError, DataFileError
from sssbathy.formats.xtf import PORT, STARBOARD, XtfChannel, XtfSonar, describe_channels, read_sonar
from sssbathy.options import StageOptions, option
from sssbathy.swath import DEFAULT_MAX_LINE_GB, Swath, check_line_size, describe_dropped, drop_unusable_pings, dropped_log_level, interpolate_held_positions

log = logging.getLogger(__name__)
# How far a ping's sample count may be off its channel's median before it counts as corrupt (odd_sample_counts).
SAMPLE_COUNT_FACTOR = 8.0

# XTF NavUnits: 0 = projected metres, 3 = longitude/latitude degrees.
NAV_UNITS_PROJECTED = 0
NAV_UNITS_LONLAT = 3
# A TimeDelay longer than this many times the recorded duration is not a range offset but a
# corrupt field: padding by it would allocate without bound.
MAX_DELAY_OVER_DURATION = 20.0


class XtfReadOptions(StageOptions):
    """How an XTF file is read into a :class:`~sssbathy.swath.Swath` (the ``readers.xtf`` stage's options but ``paths``)."""

    nav_crs: str | None = option(
        None,
        description="CRS of the recorded navigation; default EPSG:4326 for lon/lat files (NavUnits 3), "
        "required for projected navigation (NavUnits 0)",
    )
    sound_velocity: Literal["auto", "half", "full"] = option(
        "auto",
        description="how SoundVelocity is stored: 'half' (the XTF convention, ~750), 'full' (~1500), "
        "or 'auto' (values below 1000 m/s are taken as half)",
    )
    interpolate_held_nav: bool = option(
        True,
        description="interpolate positions that the navigation held over several pings (fixes slower "
        "than pings) linearly in time between fixes",
    )
    port_order: Literal["far-first", "nadir-first"] = option(
        "far-first",
        description="sample order of the port channel in the file; XTF stores port far range first",
    )
    layback: Literal["none", "recorded"] | Annotated[float, Field(ge=0)] = option(
        "none",
        description="towed sonar: how far behind the recorded position it runs along the track: 'none' "
        "(the positions are the sonar's, as most acquisition software writes them), 'recorded' (each "
        "ping's XTF Layback field), or a number of metres",
        unit="m",
    )
    frequency: Literal["first", "low", "high"] | float = option(
        "first",
        description="which port/starboard pair of a multi-frequency sidescan to read (e.g. an EdgeTech "
        "4200's 300 and 600 kHz): 'first' (lowest channel numbers), 'low', 'high', or the nearest to "
        "this many kHz",
    )
    max_line_gb: Annotated[float, Field(gt=0)] = option(
        DEFAULT_MAX_LINE_GB, description="refuse a file, or a waterfall of its pings (both channels padded to "
        "the longest ping), that would take more memory than this, before allocating it", unit="GB")



def nav_crs_problem(options: XtfReadOptions) -> str | None:
    """Why ``nav_crs``, when given, is not a CRS pyproj knows (None when it is, or not given)."""
    if options.nav_crs is None:
        return None
    try:
        parse_crs(options.nav_crs)
    except ConfigError as error:
        return str(error)
    return None


def read_xtf_swath(path: Path, options: XtfReadOptions | None = None) -> Swath:
    """One XTF file as a :class:`~sssbathy.swath.Swath` (navigation in the file's CRS), read as ``options`` say."""
    options = options or XtfReadOptions()
    return XtfToSwath(options).to_swath(read_sonar(path, options.max_line_gb))


class XtfToSwath:
    """Parsed XTF pings to a :class:`~sssbathy.swath.Swath`, as the reading options say (what is
    kept, dropped and logged: :class:`~sssbathy.readers.xtf.XtfReader`)."""

    def __init__(self, options: XtfReadOptions) -> None:
        self.options = options

    def to_swath(self, sonar: XtfSonar) -> Swath:
        """Convert parsed XTF pings into a :class:`Swath` (navigation in the file's CRS)."""
        path = sonar.path
        pairs = sidescan_pairs(sonar)
        if not pairs:
            raise DataFileError(
                f"{path}: no port/starboard sidescan channels ({describe_channels(sonar.header, sonar.packet_counts)})"
            )
        port, starboard = self._choose_pair(path, pairs)
        n_pings = len(sonar.time_s)
        if len(port.samples) != n_pings or len(starboard.samples) != n_pings:
            raise DataFileError(
                f"{path}: {n_pings} sonar pings but {len(port.samples)} port and "
                f"{len(starboard.samples)} starboard channel records"
            )
        crs = self._nav_crs(sonar)
        f = sonar.fields
        keep = ~((f["SensorXcoordinate"] == 0) & (f["SensorYcoordinate"] == 0)) & np.isfinite(sonar.time_s)
        if crs.is_geographic:
            keep &= (np.abs(f["SensorYcoordinate"]) <= 90) & (np.abs(f["SensorXcoordinate"]) <= 180)
        dropped_pings: dict[str, int] = {}
        if not keep.all():
            dropped_pings["zero or invalid navigation or time"] = int(n_pings - keep.sum())
        if not keep.any():
            raise DataFileError(f"{path}: no ping has valid navigation ({n_pings} pings read)")
        odd = odd_sample_counts(port, starboard, keep)
        if odd.any():
            dropped_pings[f"a sample count more than {SAMPLE_COUNT_FACTOR:g} times off the line's (a corrupt NumSamples)"] = int(odd.sum())
            keep &= ~odd
            if not keep.any():
                raise DataFileError(f"{path}: no ping has a usable sample count ({n_pings} pings read)")
        if dropped_pings:
            level = logging.WARNING if odd.any() else dropped_log_level(n_pings - int(keep.sum()), n_pings)
            log.log(level, "%s: dropped %d of %d pings: %s", path,
                    n_pings - int(keep.sum()), n_pings, describe_dropped(dropped_pings))

        half_speed = self._half_sound_speed(f["SoundVelocity"])
        # Any recorded delay, including an invalid one (negative, NaN), goes through the checks of _undelay.
        delayed = np.any(np.asarray(port.time_delay) != 0) or np.any(np.asarray(starboard.time_delay) != 0)
        if delayed:
            slant, port_samples, starboard_samples = self._undelay(path, port, starboard, half_speed, keep)
        else:
            port_samples, starboard_samples = port.samples, starboard.samples
            self._check_waterfall(path, port_samples + starboard_samples, keep)
            slant = np.asarray(starboard.slant_range)
            from_time = np.asarray(starboard.time_duration) * half_speed
            slant = np.where(slant > 0, slant, from_time)
        if np.any(slant[keep] <= 0):
            raise DataFileError(f"{path}: pings with neither SlantRange nor TimeDuration recorded")

        port_img, port_range = _stack(port_samples, keep, reverse=self.options.port_order == "far-first")
        stbd_img, stbd_range = _stack(starboard_samples, keep, reverse=False)
        if port_img.shape != stbd_img.shape:
            width = max(port_img.shape[1], stbd_img.shape[1])
            port_img = _pad(port_img, width)
            stbd_img = _pad(stbd_img, width)
        # A ping with fewer samples than the widest is padded at far range; its slant range grows
        # in proportion so that the sample spacing stays that ping's own.
        width = stbd_img.shape[1]
        slant = slant * width / np.maximum(stbd_range, 1)

        altitude = np.where(f["SensorPrimaryAltitude"] > 0, f["SensorPrimaryAltitude"], np.nan)
        frequency = float(np.median(starboard.frequency)) * 1000.0 if starboard.frequency else 0.0
        swath = Swath(
            source=path,
            port=port_img,
            starboard=stbd_img,
            time_s=sonar.time_s,
            x=f["SensorXcoordinate"],
            y=f["SensorYcoordinate"],
            heading_deg=f["SensorHeading"],
            pitch_deg=f["SensorPitch"],
            roll_deg=f["SensorRoll"],
            sensor_depth_m=f["SensorDepth"],
            altitude_m=altitude,
            sound_speed_mps=2.0 * half_speed,
            slant_range_m=slant,
            crs=crs,
            frequency_hz=frequency,
            dropped_pings=dropped_pings,
            source_sha256=sonar.sha256,
        )
        swath = swath.subset(keep)
        if self.options.interpolate_held_nav:
            swath.x, swath.y, changed = interpolate_held_positions(swath.time_s, swath.x, swath.y)
            if changed:
                log.info("%s: interpolated %d pings that repeated the previous navigation fix", path, changed)
        layback = self._layback(f["Layback"][keep])
        if np.any(layback > 0):
            swath.x, swath.y = behind_along_track(swath.x, swath.y, layback, crs)
            log.info("%s: sonar placed %.1f-%.1f m behind the recorded positions along the track (layback)", path,
                     float(layback.min()), float(layback.max()))
        return drop_unusable_pings(swath, path)

    def _layback(self, recorded: np.ndarray) -> np.ndarray:
        """Per-ping layback (m) that the ``layback`` option asks for."""
        choice = self.options.layback
        if choice == "none":
            return np.zeros_like(recorded)
        if choice == "recorded":
            return np.where(np.isfinite(recorded) & (recorded > 0), recorded, 0.0)
        return np.full_like(recorded, float(choice))

    def _undelay(self, path: Path, port: XtfChannel, starboard: XtfChannel, half_speed: np.ndarray,
                 keep: np.ndarray) -> tuple[np.ndarray, list[np.ndarray], list[np.ndarray]]:
        """Pings recorded after a ``TimeDelay`` as if recorded from the transmit: each channel's samples
        get ``round(delay / sample interval)`` zeros in front (the unrecorded near range, like a dark
        water column), and the slant range is that of the last sample.

        The sample interval is ``TimeDuration / samples`` (TimeDuration is the recorded time after the
        delay); a delayed file without TimeDuration is refused, since SlantRange alone does not say
        whether it counts the delay.
        """
        padded: dict[int, list[np.ndarray]] = {}
        slant = np.zeros(len(starboard.samples))
        near_first = {PORT: self.options.port_order == "nadir-first", STARBOARD: True}
        for channel in (port, starboard):
            duration = np.asarray(channel.time_duration)
            if np.any(duration[keep] <= 0):
                raise DataFileError(f"{path}: channel {channel.index} has a TimeDelay but no TimeDuration; "
                                    "the range of its samples is unknown")
            delay = np.asarray(channel.time_delay, dtype=float)
            bad = keep & ~(np.isfinite(delay) & (delay >= 0) & (delay <= MAX_DELAY_OVER_DURATION * duration))
            if bad.any():
                k = int(np.flatnonzero(bad)[0])
                raise DataFileError(f"{path}: channel {channel.index}, ping {k}: TimeDelay {delay[k]!r} s is not a delay "
                                    f"before {duration[k]!r} s of recording ({int(bad.sum())} such pings)")
            pads = []
            for k, samples in enumerate(channel.samples):
                interval = duration[k] / max(samples.size, 1)
                pads.append(int(round(channel.time_delay[k] / interval)) if interval > 0 and keep[k] else 0)
            padded_lengths = [pad + samples.size for pad, samples in zip(pads, channel.samples)]
            self._check_waterfall(path, channel.samples, keep, padded_lengths)
            rows = []
            for k, (samples, pad) in enumerate(zip(channel.samples, pads)):
                interval = duration[k] / max(samples.size, 1)
                zeros = np.zeros(pad, dtype=samples.dtype)
                rows.append(np.concatenate([zeros, samples] if near_first[channel.kind] else [samples, zeros]))
                if channel is starboard:
                    slant[k] = (pad + samples.size) * interval * half_speed[k]
            padded[channel.kind] = rows
        log.info("%s: TimeDelay of %.1f-%.1f ms; the unrecorded near range is padded with zero samples", path,
                 1e3 * min(port.time_delay + starboard.time_delay), 1e3 * max(port.time_delay + starboard.time_delay))
        return slant, padded[PORT], padded[STARBOARD]

    def _check_waterfall(self, path: Path, samples: list[np.ndarray], keep: np.ndarray,
                         lengths: list[int] | None = None) -> None:
        """Refuse (``max_line_gb``) a waterfall of two channels of ``len(keep)`` pings, each as wide as
        the longest kept ping of ``samples`` (``lengths``: their lengths once padded), before it is made."""
        n_pings = len(keep)
        lengths = lengths if lengths is not None else [row.size for row in samples]
        kept = [length for k, length in enumerate(lengths) if keep[k % n_pings]]
        if not kept:
            return
        width, itemsize = max(kept), samples[0].dtype.itemsize
        check_line_size(path, 2.0 * n_pings * width * itemsize, self.options.max_line_gb,
                        f"the waterfall ({n_pings} pings x 2 channels x {width} samples)")

    def _choose_pair(self, path: Path, pairs: list[tuple[XtfChannel, XtfChannel]]) -> tuple[XtfChannel, XtfChannel]:
        """The port/starboard pair the ``frequency`` option asks for."""
        choice = self.options.frequency
        if len(pairs) == 1:
            return pairs[0]
        khz = [channel_khz(port) for port, _ in pairs]
        if choice == "first":
            chosen = 0
        elif choice in ("low", "high"):
            if any(not np.isfinite(f) for f in khz):
                raise DataFileError(f"{path}: sidescan channels without a recorded frequency; "
                                    f"set the readers.xtf option frequency to 'first'")
            chosen = int(np.argmin(khz) if choice == "low" else np.argmax(khz))
        else:
            chosen = int(np.nanargmin(np.abs(np.asarray(khz) - float(choice))))
        listed = ", ".join(f"{f:.0f} kHz (channels {p.index}/{s.index})" for f, (p, s) in zip(khz, pairs))
        log.info("%s: sidescan pairs at %s; reading %.0f kHz (readers.xtf option frequency: %s)", path,
                 listed, khz[chosen], choice)
        return pairs[chosen]

    def _nav_crs(self, sonar: XtfSonar) -> CRS:
        units = sonar.header.NavUnits
        if self.options.nav_crs:
            return CRS.from_user_input(self.options.nav_crs)
        if units == NAV_UNITS_LONLAT:
            return CRS.from_epsg(4326)
        raise DataFileError(
            f"{sonar.path}: navigation is projected (NavUnits {units}); set the readers.xtf option nav_crs "
            "to its CRS, e.g. EPSG:32633"
        )

    def _half_sound_speed(self, sound_velocity: np.ndarray) -> np.ndarray:
        mode = self.options.sound_velocity
        if mode == "auto":
            return np.where(sound_velocity < 1000.0, sound_velocity, sound_velocity / 2.0)
        return sound_velocity if mode == "half" else sound_velocity / 2.0


def behind_along_track(x: np.ndarray, y: np.ndarray, layback_m: np.ndarray, crs: CRS) -> tuple[np.ndarray, np.ndarray]:
    """Positions ``layback_m`` behind ``(x, y)`` along the path the positions themselves trace.

    A towed sonar follows the vessel's track, so at each ping it is where the vessel was when it had
    come ``layback_m`` less far, also through turns (a shift against the heading would cut corners).
    Before the first recorded position the path is continued straight back along its first
    metre. Distances are geodesic for a geographic ``crs``, planar otherwise.
    """
    n = x.size
    if n < 2:
        return x.copy(), y.copy()
    if crs.is_geographic:
        geod = crs.get_geod()
        _, _, step = geod.inv(x[:-1], y[:-1], x[1:], y[1:])
    else:
        step = np.hypot(np.diff(x), np.diff(y))
    along = np.r_[0.0, np.cumsum(step)]
    target = along - layback_m
    new_x = np.interp(target, along, x)
    new_y = np.interp(target, along, y)
    before = target < 0
    if np.any(before):
        # The first stretch of at least a metre gives the direction to continue back in.
        k = min(int(np.searchsorted(along, 1.0)), n - 1)
        length = max(along[k], 1e-9)
        if crs.is_geographic:
            azimuth = geod.inv(x[0], y[0], x[k], y[k])[0]
            back_x, back_y, _ = geod.fwd(np.full(before.sum(), x[0]), np.full(before.sum(), y[0]),
                                         np.full(before.sum(), azimuth + 180.0), -target[before])
            new_x[before], new_y[before] = back_x, back_y
        else:
            ux, uy = (x[k] - x[0]) / length, (y[k] - y[0]) / length
            new_x[before] = x[0] + ux * target[before]
            new_y[before] = y[0] + uy * target[before]
    return new_x, new_y


def channel_khz(channel: XtfChannel) -> float:
    """A channel's recorded frequency (median over its pings, kHz); NaN when none is recorded."""
    recorded = [f for f in channel.frequency if f > 0]
    return float(np.median(recorded)) if recorded else float("nan")


def sidescan_pairs(sonar: XtfSonar) -> list[tuple[XtfChannel, XtfChannel]]:
    """Port/starboard channel pairs of the file, in channel order.

    The k-th port channel is paired with the starboard channel of the same frequency (the k-th
    starboard channel when the file records no frequencies): dual-frequency sonars write, for
    example, low-frequency port and starboard as channels 0 and 1 and high-frequency as 2 and 3.
    """
    ports = [c for _, c in sorted(sonar.channels.items()) if c.kind == PORT]
    starboards = [c for _, c in sorted(sonar.channels.items()) if c.kind == STARBOARD]
    pairs = []
    for k, port in enumerate(ports):
        same = [s for s in starboards if np.isclose(channel_khz(s), channel_khz(port), rtol=1e-3)]
        match = same[0] if same else (starboards[k] if k < len(starboards) else None)
        if match is not None:
            starboards.remove(match)
            pairs.append((port, match))
    return pairs


def odd_sample_counts(port: XtfChannel, starboard: XtfChannel, keep: np.ndarray) -> np.ndarray:
    """Pings whose sample count on either channel is more than ``SAMPLE_COUNT_FACTOR`` times off
    that channel's median over the kept pings.

    A sonar changes its sample count with its range setting by a factor of 2-4 at most between
    neighbouring settings, and the slant range is scaled to each ping's own count; a count of 2
    (or 60,000) among pings of 1,024 is a corrupt field, which would otherwise stretch the ping's
    slant range hundreds of times or allocate an image that wide for every ping.
    """
    odd = np.zeros(keep.size, dtype=bool)
    for channel in (port, starboard):
        counts = np.array([s.size for s in channel.samples], dtype=np.float64)
        typical = float(np.median(counts[keep])) if keep.any() else 0.0
        if typical > 0:
            odd |= (counts * SAMPLE_COUNT_FACTOR < typical) | (counts > SAMPLE_COUNT_FACTOR * typical)
    return odd


def _stack(samples: list[np.ndarray], keep: np.ndarray, reverse: bool) -> tuple[np.ndarray, np.ndarray]:
    """Stack per-ping sample vectors into an image, nadir first, padding short pings at far range.

    The width is that of the widest kept ping; pings not kept (dropped later) are left empty.
    """
    lengths = np.array([s.size for s in samples])
    width = int(lengths[keep].max()) if keep.any() else 0
    image = np.zeros((len(samples), width), dtype=samples[0].dtype if samples else np.uint16)
    for k, row in enumerate(samples):
        if keep[k]:
            image[k, : row.size] = row[::-1] if reverse else row
    return image, lengths


def _pad(image: np.ndarray, width: int) -> np.ndarray:
    if image.shape[1] == width:
        return image
    out = np.zeros((image.shape[0], width), dtype=image.dtype)
    out[:, : image.shape[1]] = image
    return out
