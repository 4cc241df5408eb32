"""Sidescan image formation over a 3-D terrain, ping by ping.

For each ping and side, the seabed is sampled along the across-track line of the fan (ground
steps of half a range bin out to the maximum range). For every seabed sample ``j`` at ground
distance ``a_j``:

- slant range ``r_j = sqrt(a_j^2 + l_j^2 + dz_j^2)`` with ``dz_j`` the depth below the sonar and
  ``l_j = dz_j tan(pitch)`` the along-track offset of the tilted fan;
- occlusion: the sample is lit only if its depression angle ``atan(dz_j / a_j)`` is not above the
  smallest depression angle of any nearer sample (a nearer sample standing higher blocks it);
- local incidence angle ``theta`` between the ray and the 3-D terrain normal; backscatter
  ``BS = m (L(theta) + s exp(-theta^2 / 2 w^2))`` with the material strength ``m``, the
  scattering law ``L`` (:mod:`sssbathy.sim.scattering`; by default ``cos^n theta``, ``n = 2`` is
  Lambert's law) and a specular term of strength ``s`` and width ``w`` that brightens the
  near-nadir return;
- the vertical beam pattern ``b(beta - tilt - roll)`` at depression ``beta``
  (:mod:`sssbathy.sim.beam_pattern`; by default ``2^(-(x / (width / 2))^2)``; two-way: ``b^2``),
  roll moving the starboard beam down and the port beam up;
- two-way spreading ``r^-4`` times the along-track footprint ``~ r`` (so ``r^-3``), two-way
  absorption ``10^(-2 alpha r / 10)`` with ``alpha(f)`` from Ainslie and McColm (1998), and the
  ground area of the sample ``a_{j+1} - a_j``.

The energy of all lit samples whose range falls in a range bin is summed into that bin, so a bin
that covers more ground (near nadir, slopes facing the sonar) is brighter. A time-varying gain
``r^3 10^(2 alpha r / 10)`` with a residual error then compensates spreading and absorption
(or another gain law, :mod:`sssbathy.sim.receiver`), followed by multiplicative speckle (gamma,
``looks`` looks, or K-distributed), additive electronic noise and
quantisation to uint16 (saturating at the top). Bins before the first bottom return get only
noise (the water-column gap).

The per-pixel truth is the first lit seabed sample in each bin (depth, position) with a code:
0 seabed, 1 water column (nadir gap), 2 shadow, 3 no seabed (beyond the terrain or the range).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sssbathy.sim.beam_pattern import beam_intensity
from sssbathy.sim.receiver import apply_agc, speckle, tvg_gain
from sssbathy.sim.scattering import ScatteringLaw
from sssbathy.sim.surface import SurfaceSpec, blank_near_range, multipath_range, surface_echo, wave_elevation
from sssbathy.sim.survey import Track
from sssbathy.sim.terrain import Terrain

SEABED, WATER_COLUMN, SHADOW, NO_SEABED = 0, 1, 2, 3
SAMPLE_MAX = 65535


@dataclass(frozen=True)
class SonarSpec:
    """The sidescan and how its image is formed (see the module docs for the equations)."""

    range_m: float = 50.0
    samples: int = 1024
    frequency_hz: float = 400_000.0
    sound_speed_mps: float = 1500.0
    beam_tilt_deg: float = 15.0
    beam_width_deg: float = 50.0
    specular_strength: float = 0.5
    specular_width_deg: float = 6.0
    tvg_error: float = 0.1
    looks: float = 4.0
    noise_level: float = 0.02
    gain: float = 6000.0
    surface: SurfaceSpec = SurfaceSpec()
    # The families of image formation (sssbathy.sim.scattering, beam_pattern, receiver); the
    # defaults are the simulator's models from before the families existed.
    scattering: ScatteringLaw = ScatteringLaw()
    beam_pattern: str = "gaussian"
    tvg_law: str = "matched"
    speckle: str = "rayleigh"
    k_shape: float = 2.0


def absorption_db_per_m(frequency_hz: float, temperature_c: float = 10.0, salinity: float = 35.0,
                        depth_km: float = 0.02, ph: float = 8.0) -> float:
    """Sea-water absorption (dB/m), Ainslie and McColm (1998): boric acid, MgSO4 and pure water terms."""
    f = frequency_hz / 1000.0
    f1 = 0.78 * np.sqrt(salinity / 35.0) * np.exp(temperature_c / 26.0)
    f2 = 42.0 * np.exp(temperature_c / 17.0)
    boric = 0.106 * f1 * f**2 / (f1**2 + f**2) * np.exp((ph - 8.0) / 0.56)
    mgso4 = 0.52 * (1 + temperature_c / 43.0) * (salinity / 35.0) * f2 * f**2 / (f2**2 + f**2) * np.exp(-depth_km / 6.0)
    water = 0.00049 * f**2 * np.exp(-(temperature_c / 27.0 + depth_km / 17.0))
    return float((boric + mgso4 + water) / 1000.0)


class TerrainSampler:
    """Bilinear depth and depth-gradient look-ups on a terrain (NaN outside it)."""

    def __init__(self, terrain: Terrain) -> None:
        self.terrain = terrain
        gy, gx = np.gradient(terrain.depth_m.astype(np.float32), terrain.cell_m)
        # One (rows, cols, 3) array of depth, d depth / d east, d depth / d north, so that one
        # gather fetches all three. np.gradient's first axis runs southwards: d/d north = -gy.
        self.planes = np.stack([terrain.depth_m.astype(np.float32), gx, -gy], axis=-1).astype(np.float32)

    def sample(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        t = self.terrain
        col = (x - t.x0) / t.cell_m - 0.5
        row = (t.y1 - y) / t.cell_m - 0.5
        rows, cols = t.shape
        inside = (col >= 0) & (row >= 0) & (col <= cols - 1.001) & (row <= rows - 1.001)
        c0 = np.clip(col, 0, cols - 2).astype(np.int64)
        r0 = np.clip(row, 0, rows - 2).astype(np.int64)
        fc = np.clip(col - c0, 0.0, 1.0)[..., None]
        fr = np.clip(row - r0, 0.0, 1.0)[..., None]
        p = self.planes
        v = (p[r0, c0] * (1 - fc) + p[r0, c0 + 1] * fc) * (1 - fr) + (p[r0 + 1, c0] * (1 - fc) + p[r0 + 1, c0 + 1] * fc) * fr
        v = np.where(inside[..., None], v, np.nan)
        return v[..., 0], v[..., 1], v[..., 2]

    def backscatter(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        t = self.terrain
        col = np.clip(((x - t.x0) / t.cell_m).astype(np.int64), 0, t.shape[1] - 1)
        row = np.clip(((t.y1 - y) / t.cell_m).astype(np.int64), 0, t.shape[0] - 1)
        return t.backscatter[row, col]


@dataclass
class FormedLine:
    """The simulated waterfall of one line and its per-pixel truth (both sides, nadir first)."""

    port: np.ndarray
    starboard: np.ndarray
    truth_depth: dict[str, np.ndarray]
    truth_x: dict[str, np.ndarray]
    truth_y: dict[str, np.ndarray]
    truth_code: dict[str, np.ndarray]


def form_line(sampler: TerrainSampler, track: Track, sensor_depth_m: np.ndarray, sonar: SonarSpec,
              rng: np.random.Generator, chunk: int = 96, surface_rng: np.random.Generator | None = None,
              hull_mounted: bool = False, ping_rate_hz: float = 10.0) -> FormedLine:
    """Simulate both channels of a line flown along ``track`` (true motion) at ``sensor_depth_m``.

    The sea surface's part (``sonar.surface``, :mod:`sssbathy.sim.surface`) draws from
    ``surface_rng`` only, so that turning it on leaves every other draw of a survey as it was;
    ``hull_mounted`` and ``ping_rate_hz`` set how the waves move the surface echo.
    """
    n_pings, n = track.x.size, sonar.samples
    dr = sonar.range_m / n
    da = dr / 2.0
    ground = (np.arange(int(np.ceil(sonar.range_m / da)) + 1) + 0.5) * da
    alpha = absorption_db_per_m(sonar.frequency_hz)
    r_bins = (np.arange(n) + 0.5) * dr
    # Residual TVG error: a smooth random gain error over range, per line.
    u = r_bins / sonar.range_m
    tvg_residual = 1.0 + sonar.tvg_error * (rng.normal() * (u - 0.5) + rng.normal() * (u**2 - 1 / 3))
    tvg = tvg_gain(sonar.tvg_law, r_bins, alpha, sonar.range_m) * np.clip(tvg_residual, 0.2, None)

    images = {side: np.zeros((n_pings, n)) for side in ("port", "starboard")}
    truth = {key: {side: np.full((n_pings, n), np.nan) for side in ("port", "starboard")} for key in ("depth", "x", "y")}
    codes = {side: np.full((n_pings, n), NO_SEABED, dtype=np.uint8) for side in ("port", "starboard")}
    for start in range(0, n_pings, chunk):
        sl = slice(start, min(start + chunk, n_pings))
        for side_name, side in (("port", -1.0), ("starboard", 1.0)):
            _form_chunk(sampler, track, sensor_depth_m, sonar, sl, side, ground, da, dr, alpha,
                        images[side_name], truth["depth"][side_name], truth["x"][side_name],
                        truth["y"][side_name], codes[side_name])

    reference = None
    quantised = {}
    surface_rng = surface_rng if surface_rng is not None else np.random.default_rng(0)
    if sonar.surface.level > 0:
        wave = wave_elevation(n_pings, ping_rate_hz, sonar.surface.wave_rms_m(hull_mounted),
                              sonar.surface.peak_period_s, surface_rng)
        surface_distance = np.asarray(sensor_depth_m, dtype=np.float64) + wave
    for side_name in ("port", "starboard"):
        image = images[side_name] * tvg[None, :] / dr
        if sonar.tvg_law == "agc":
            image = apply_agc(image)
        image *= speckle(sonar.speckle, sonar.looks, sonar.k_shape, image.shape, rng)
        image *= sonar.gain
        if reference is None:
            seabed = image[codes[side_name] == SEABED]
            reference = float(np.median(seabed)) if seabed.size else sonar.gain
        if sonar.surface.level > 0:
            image += surface_echo(n, dr, surface_distance, sonar.surface, reference, surface_rng)
        image += np.abs(rng.normal(0.0, sonar.noise_level * reference, image.shape))
        blank_near_range(image, dr, sonar.surface.blanking_m)
        quantised[side_name] = np.clip(np.rint(image), 0, SAMPLE_MAX).astype(np.uint16)
    return FormedLine(quantised["port"], quantised["starboard"], truth["depth"], truth["x"], truth["y"], codes)


def _form_chunk(sampler, track, sensor_depth, sonar, sl, side, ground, da, dr, alpha,
                image, t_depth, t_x, t_y, codes) -> None:
    heading = np.radians(track.heading_deg[sl])[:, None]
    pitch = np.radians(track.pitch_deg[sl])[:, None]
    roll = np.radians(track.roll_deg[sl])[:, None]
    sx, sy = track.x[sl][:, None], track.y[sl][:, None]
    ds = sensor_depth[sl][:, None]
    fx, fy = np.sin(heading), np.cos(heading)
    rx, ry = np.cos(heading) * side, -np.sin(heading) * side
    a = ground[None, :]

    # The fan is tilted by pitch: the along-track offset depends on the depth found, so iterate
    # once from the depth under the sonar.
    nadir_depth, _, _ = sampler.sample(sx[:, 0], sy[:, 0])
    along = (np.nan_to_num(nadir_depth, nan=0.0)[:, None] - ds) * np.tan(pitch)
    for _ in range(2):
        gx = sx + along * fx + a * rx
        gy = sy + along * fy + a * ry
        depth, ddx, ddy = sampler.sample(gx, gy)
        dz = depth - ds
        along = np.nan_to_num(dz, nan=0.0) * np.tan(pitch)
    r = np.sqrt(a**2 + along**2 + dz**2)

    # Occlusion along the ray fan: lit if no nearer sample has a smaller depression angle.
    depression = np.arctan2(dz, a)
    finite = np.isfinite(depression)
    running_min = np.minimum.accumulate(np.where(finite, depression, np.inf), axis=1)
    lit = finite & (dz > 0) & (depression <= running_min + 1e-9)

    norm = np.sqrt(ddx**2 + ddy**2 + 1.0)
    vx, vy, vz = (gx - sx) / r, (gy - sy) / r, -dz / r  # unit ray, z up
    cos_inc = -(vx * ddx + vy * ddy + vz * 1.0) / norm
    cos_inc = np.clip(np.nan_to_num(cos_inc, nan=0.0), 0.0, 1.0)
    lit &= cos_inc > 0
    theta = np.arccos(cos_inc)
    strength = sampler.backscatter(gx, gy)
    bs = strength * (sonar.scattering(cos_inc)
                     + sonar.specular_strength * np.exp(-0.5 * (theta / np.radians(sonar.specular_width_deg)) ** 2))
    beta = depression - (np.radians(sonar.beam_tilt_deg) + side * roll)
    beam = beam_intensity(sonar.beam_pattern, beta, np.radians(sonar.beam_width_deg))
    energy = bs * beam**2 * 10 ** (-2 * alpha * r / 10.0) * da / np.maximum(r, 1e-3) ** 3

    n = image.shape[1]
    rows = np.broadcast_to(np.arange(sl.stop - sl.start)[:, None], r.shape)
    size = (sl.stop - sl.start) * n
    # Each sample stands for the ground half a step either side of it, i.e. a range interval;
    # its energy is shared between the (at most two) range bins that interval overlaps, so the
    # image has no aliasing from where samples happen to fall (cloud-in-cell in range).
    r_filled = np.where(np.isfinite(r), r, np.inf)
    r_lo = np.minimum(r_filled, np.r_["1", r_filled[:, :1], 0.5 * (r_filled[:, 1:] + r_filled[:, :-1])])
    r_hi = np.maximum(r_filled, np.r_["1", 0.5 * (r_filled[:, 1:] + r_filled[:, :-1]), r_filled[:, -1:]])
    r_lo, r_hi = np.minimum(r_lo, r_hi), np.maximum(r_lo, r_hi)
    b0 = np.floor(r_lo / dr)
    with np.errstate(invalid="ignore"):  # r_hi = r_lo = inf beyond the terrain
        share0 = np.where(r_hi > r_lo, np.clip(((b0 + 1) * dr - r_lo) / np.maximum(r_hi - r_lo, 1e-12), 0.0, 1.0), 1.0)
    for bins, weight in ((b0, share0), (b0 + 1, 1.0 - share0)):
        use = lit & np.isfinite(bins) & (bins < n) & (weight > 0)
        key = (rows[use] * n + bins[use]).astype(np.int64)
        image[sl] += np.bincount(key, weights=(energy * weight)[use], minlength=size).reshape(-1, n)
    if sonar.surface.multipath > 0:
        # The once surface-bounced seabed echo, at its apparent range; scaled by (r / r_m)^3 so
        # that after the gain (which grows as r^3) it is `multipath` times the direct echo.
        r_m = multipath_range(r, along, a, depth, ds)
        bins_m = np.floor(np.nan_to_num(r_m, nan=np.inf) / dr)
        use = lit & np.isfinite(bins_m) & (bins_m < n)
        key = (rows[use] * n + bins_m[use]).astype(np.int64)
        weights = (energy * sonar.surface.multipath * (r / np.maximum(r_m, 1e-3)) ** 3
                   * 10 ** (-2 * alpha * (r_m - r) / 10.0))[use]
        image[sl] += np.bincount(key, weights=weights, minlength=size).reshape(-1, n)

    bins = np.floor(np.nan_to_num(r, nan=np.inf) / dr)
    in_range = np.isfinite(bins) & (bins < n)
    key = (rows * n + np.where(in_range, bins, 0)).astype(np.int64)
    use = in_range & lit

    # Truth: first lit sample (nearest to nadir) in each bin.
    flat_key = key[use]
    first = np.unique(flat_key, return_index=True)
    idx = np.flatnonzero(use.ravel())[first[1]]
    k = first[0]
    view = lambda arr: arr[sl].reshape(-1)  # noqa: E731
    view(t_depth)[k] = depth.ravel()[idx]
    view(t_x)[k] = gx.ravel()[idx]
    view(t_y)[k] = gy.ravel()[idx]
    code = np.full(size, NO_SEABED, dtype=np.uint8)
    seabed_any = np.bincount(key[in_range & finite], minlength=size) > 0
    code[seabed_any] = SHADOW
    code[k] = SEABED
    # Water column: bins nearer than the first bottom return of the ping.
    first_return = np.nanmin(np.where(finite & in_range, r, np.nan), axis=1)
    r_bins = (np.arange(n) + 0.5) * dr
    wc = r_bins[None, :] < np.nan_to_num(first_return, nan=np.inf)[:, None]
    code = code.reshape(-1, n)
    # Bins with no seabed sample between the first return and the last seabed sample in range
    # (behind a steep drop, where range jumps) get no echo either: they are shadow too.
    last_return = np.nanmax(np.where(finite & in_range, r, np.nan), axis=1)
    inside = r_bins[None, :] < np.nan_to_num(last_return, nan=-np.inf)[:, None]
    code[inside & (code == NO_SEABED) & ~wc] = SHADOW
    code[wc & (code != SEABED)] = WATER_COLUMN
    codes[sl] = code
