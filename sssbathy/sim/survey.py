"""Survey tracks: lawn-mower lines, crossing lines, optional turns, vehicle motion, navigation error."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Track:
    """True and recorded motion of one survey line, one entry per ping.

    ``x``/``y`` are the true sonar positions (metres, projected); ``nav_x``/``nav_y`` what the
    navigation recorded (true + drift + noise). Headings are grid headings in degrees.
    """

    time_s: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading_deg: np.ndarray
    pitch_deg: np.ndarray
    roll_deg: np.ndarray
    nav_x: np.ndarray
    nav_y: np.ndarray
    nav_heading_deg: np.ndarray


@dataclass(frozen=True)
class MotionSpec:
    """Vehicle motion and navigation error.

    Attributes:
        speed_mps: mean speed over ground; ``speed_variation`` relative slow changes.
        heading_wander_deg: RMS of the slow heading wander around the line direction.
        pitch_rms_deg, roll_rms_deg: RMS attitude oscillation (periods of a few seconds).
        nav_offset_m: RMS constant position error per line (between-line error).
        nav_walk: random-walk strength of the position error along a line: its RMS after t seconds
            is nav_walk x sqrt(t / 1 s) metres.
        nav_noise_m: RMS white position noise per ping.
        heading_noise_deg: RMS white noise of the recorded heading.
    """

    speed_mps: float = 1.5
    speed_variation: float = 0.05
    heading_wander_deg: float = 2.0
    pitch_rms_deg: float = 1.0
    roll_rms_deg: float = 1.5
    nav_offset_m: float = 0.2
    nav_walk: float = 0.02
    nav_noise_m: float = 0.02
    heading_noise_deg: float = 0.2


def smooth_series(n: int, correlation: int, rng: np.random.Generator) -> np.ndarray:
    """Unit-RMS noise with roughly ``correlation`` samples of memory."""
    if n == 0:
        return np.zeros(0)
    white = rng.normal(size=n + 4 * correlation)
    kernel = np.exp(-0.5 * (np.arange(-2 * correlation, 2 * correlation + 1) / max(correlation, 1)) ** 2)
    smooth = np.convolve(white, kernel / kernel.sum(), mode="same")[2 * correlation : 2 * correlation + n]
    std = smooth.std()
    return smooth / std if std > 0 else smooth


def lawnmower_waypoints(bounds: tuple[float, float, float, float], direction_deg: float, spacing_m: float,
                        n_lines: int, margin_m: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """Start and end points of ``n_lines`` parallel lines at ``direction_deg`` across ``bounds``.

    Lines alternate direction (lawn-mower) and are centred on the area. Each line is the chord of
    the area shrunk by ``margin_m`` (so oblique lines end at the edge too, not beyond it); a line
    whose offset leaves no chord keeps a 2 m stub at its centre.
    """
    west, south, east, north = bounds
    cx, cy = (west + east) / 2, (south + north) / 2
    a = np.radians(direction_deg)
    along = np.array([np.sin(a), np.cos(a)])
    across = np.array([np.cos(a), -np.sin(a)])
    low = np.array([west + margin_m, south + margin_m])
    high = np.array([east - margin_m, north - margin_m])
    lines = []
    for i in range(n_lines):
        offset = (i - (n_lines - 1) / 2) * spacing_m
        centre = np.array([cx, cy]) + offset * across
        # Slab clipping: the range of t where centre + t * along stays inside [low, high] on both axes.
        t_min, t_max = -np.inf, np.inf
        for axis in range(2):
            if abs(along[axis]) < 1e-12:
                if not low[axis] <= centre[axis] <= high[axis]:
                    t_min, t_max = 0.0, 0.0
                continue
            t1, t2 = sorted(((low[axis] - centre[axis]) / along[axis], (high[axis] - centre[axis]) / along[axis]))
            t_min, t_max = max(t_min, t1), min(t_max, t2)
        if not t_max - t_min > 2.0:
            t_min, t_max = -1.0, 1.0
        start, end = centre + t_min * along, centre + t_max * along
        lines.append((start, end) if i % 2 == 0 else (end, start))
    return lines


def line_track(start: np.ndarray, end: np.ndarray, ping_rate_hz: float, spec: MotionSpec,
               rng: np.random.Generator, t0: float, turn_radius_m: float = 0.0) -> Track:
    """Ping-by-ping motion along ``start -> end`` (plus a half-circle turn at the end if a radius is given).

    Pings are at a fixed rate; speed changes change the along-track spacing between them.
    """
    vector = end - start
    length = float(np.hypot(*vector))
    direction = float(np.arctan2(vector[0], vector[1]))
    turn_length = np.pi * turn_radius_m if turn_radius_m > 0 else 0.0
    total = length + turn_length
    step = spec.speed_mps / ping_rate_hz
    n_guess = int(total / step * 1.3) + 10
    speed_factor = 1.0 + spec.speed_variation * smooth_series(n_guess, int(20 * ping_rate_hz), rng)
    s = np.concatenate([[0.0], np.cumsum(step * speed_factor[1:])])
    s = s[s <= total]
    n = s.size
    time_s = t0 + np.arange(n) / ping_rate_hz

    straight = s <= length
    px = start[0] + np.sin(direction) * np.minimum(s, length)
    py = start[1] + np.cos(direction) * np.minimum(s, length)
    base_heading = np.full(n, direction)
    if turn_length > 0 and (~straight).any():
        # Turn to starboard around a centre to the right of the end point.
        phi = (s[~straight] - length) / turn_radius_m
        right = np.array([np.cos(direction), -np.sin(direction)])
        centre = end + turn_radius_m * right
        px[~straight] = centre[0] - turn_radius_m * np.cos(direction + phi)
        py[~straight] = centre[1] + turn_radius_m * np.sin(direction + phi)
        base_heading[~straight] = direction + phi

    wander = np.radians(spec.heading_wander_deg) * smooth_series(n, int(15 * ping_rate_hz), rng)
    # Heading wander bends the track: integrate the sideways motion it causes.
    sideways = np.concatenate([[0.0], np.cumsum(np.sin(wander[1:]) * np.diff(s))])
    px = px + np.cos(base_heading) * sideways
    py = py - np.sin(base_heading) * sideways
    heading = np.degrees(base_heading + wander) % 360.0
    pitch = spec.pitch_rms_deg * smooth_series(n, int(3 * ping_rate_hz), rng)
    roll = spec.roll_rms_deg * smooth_series(n, int(2 * ping_rate_hz), rng)

    offset = rng.normal(0.0, spec.nav_offset_m, 2)
    # Random-walk drift whose RMS grows as nav_walk x sqrt(t / 1 s).
    dt = 1.0 / ping_rate_hz
    drift = np.cumsum(rng.normal(0.0, spec.nav_walk * np.sqrt(dt), (n, 2)), axis=0)
    noise = rng.normal(0.0, spec.nav_noise_m, (n, 2))
    nav_x = px + offset[0] + drift[:, 0] + noise[:, 0]
    nav_y = py + offset[1] + drift[:, 1] + noise[:, 1]
    nav_heading = (heading + rng.normal(0.0, spec.heading_noise_deg, n)) % 360.0
    return Track(time_s, px, py, heading, pitch, roll, nav_x, nav_y, nav_heading)
