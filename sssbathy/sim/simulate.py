"""``simulate_survey``: terrain, tracks and sonar images written as XTF, npz, truth and a GeoTIFF."""

from __future__ import annotations

import dataclasses
import json
import logging
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import rasterio
from affine import Affine
from pyproj import CRS, Transformer

from sssbathy import __version__
from sssbathy.atomic import atomic_path
from sssbathy.crs import utm_crs_for
from sssbathy.formats.npz import save_swath
from sssbathy.formats.xtf_write import write_xtf
from sssbathy.progress import progress
from sssbathy.sim.settings import SimSettings
from sssbathy.sim.sonar import SonarSpec, TerrainSampler, form_line
from sssbathy.sim.scattering import ScatteringLaw
from sssbathy.sim.surface import SurfaceSpec
from sssbathy.sim.survey import MotionSpec, Track, lawnmower_waypoints, line_track
from sssbathy.sim.terrain import Terrain, TerrainSpec, generate_terrain
from sssbathy.swath import Swath
from sssbathy.writers.geotiff import NODATA, PROFILE

log = logging.getLogger(__name__)

TRUTH_FORMAT = "sssbathy-sim-truth"


@dataclass
class SimulatedSurvey:
    """Where a simulated survey was written, and its settings."""

    out_dir: Path
    crs: CRS
    lines_xtf: list[Path]
    lines_npz: list[Path]
    truth: list[Path]
    terrain_path: Path
    manifest_path: Path
    settings: SimSettings
    seconds: float


def sonar_spec(s: SimSettings) -> SonarSpec:
    """The image-formation parameters of ``s``."""
    return SonarSpec(
        range_m=s.range_m, samples=s.samples, frequency_hz=s.frequency_hz, beam_tilt_deg=s.beam_tilt_deg,
        beam_width_deg=s.beam_width_deg, specular_strength=s.specular_strength,
        specular_width_deg=s.specular_width_deg, tvg_error=s.tvg_error, looks=s.looks, noise_level=s.noise_level,
        surface=SurfaceSpec(level=s.surface_echo, sea_state=s.sea_state, looks=s.surface_looks, multipath=s.multipath,
                            blanking_m=s.near_blanking_m),
        scattering=ScatteringLaw(s.scattering_law, exponent=s.scatter_exponent, facet_slope_deg=s.facet_slope_deg,
                                 grazing_exponent=s.grazing_exponent, mixture_weight=s.mixture_weight),
        beam_pattern=s.beam_pattern, tvg_law=s.tvg_law, speckle=s.speckle, k_shape=s.k_shape,
    )


def across_track_room(start: np.ndarray, end: np.ndarray, bounds: tuple[float, float, float, float]) -> float:
    """Least distance (m) from the line ``start -> end`` to the edge of ``bounds``, looking square to the line from either end."""
    west, south, east, north = bounds
    along = (end - start) / max(float(np.hypot(*(end - start))), 1e-9)
    room = np.inf
    for point in (start, end):
        for normal in (np.array([along[1], -along[0]]), np.array([-along[1], along[0]])):
            for axis, (low, high) in enumerate(((west, east), (south, north))):
                if abs(normal[axis]) > 1e-12:  # distance along the normal to the side it points at
                    room = min(room, ((high if normal[axis] > 0 else low) - point[axis]) / normal[axis])
    return float(room)


def simulate_survey(settings: SimSettings, out_dir: Path, seed: int, extra_manifest: dict[str, Any] | None = None) -> SimulatedSurvey:
    """Simulate a survey with ``settings`` and write it under ``out_dir`` (see docs/simulator.md)."""
    started = time.perf_counter()
    rng = np.random.default_rng(seed)
    # The sea surface draws from its own stream: a survey without it is what it was before it existed.
    surface_rng = np.random.default_rng([seed, 17])
    crs = utm_crs_for(settings.origin_lon, settings.origin_lat)
    x0, y0 = Transformer.from_crs(4326, crs, always_xy=True).transform(settings.origin_lon, settings.origin_lat)
    x0, y0 = float(np.floor(x0)), float(np.floor(y0))
    spec = TerrainSpec(
        min_depth_m=settings.min_depth_m, max_depth_m=settings.max_depth_m, hill_scale_m=settings.hill_scale_m,
        roughness_rms_m=settings.roughness_rms_m, ripple_amplitude_m=settings.ripple_amplitude_m,
        ripple_wavelength_m=settings.ripple_wavelength_m, boulders_per_ha=settings.boulders_per_ha,
        boulder_clustering=settings.boulder_clustering, flatness=settings.flatness,
        material_contrast=settings.material_contrast,
    )
    apron = settings.apron_m
    terrain = generate_terrain(spec, settings.width_m + 2 * apron, settings.height_m + 2 * apron, settings.cell_m,
                               x0 - apron, y0 - apron, rng)
    log.info("terrain %d x %d cells, depth %.2f-%.2f m", terrain.shape[1], terrain.shape[0],
             float(terrain.depth_m.min()), float(terrain.depth_m.max()))
    sampler = TerrainSampler(terrain)
    motion = MotionSpec(
        speed_mps=settings.speed_mps, speed_variation=settings.speed_variation,
        heading_wander_deg=settings.heading_wander_deg, pitch_rms_deg=settings.pitch_rms_deg,
        roll_rms_deg=settings.roll_rms_deg, nav_offset_m=settings.nav_offset_m, nav_walk=settings.nav_walk,
        nav_noise_m=settings.nav_noise_m, heading_noise_deg=settings.heading_noise_deg,
    )
    sonar = sonar_spec(settings)
    ping_rate = settings.ping_rate_fraction * 1500.0 / (2.0 * settings.range_m)
    west, south, east, north = terrain.bounds
    bounds = (west + apron, south + apron, east - apron, north - apron)  # the surveyed area: lines stay inside it
    segments = lawnmower_waypoints(bounds, settings.line_direction_deg, settings.line_spacing_m, settings.lines, settings.margin_m)
    segments += lawnmower_waypoints(bounds, settings.line_direction_deg + 90.0, settings.crossing_spacing_m,
                                    settings.crossing_lines, settings.margin_m)
    room = min((across_track_room(start, end, terrain.bounds) for start, end in segments), default=np.inf)
    if room < settings.range_m:
        # The far range then images "no seabed", which no real survey has (docs/simulator.md).
        log.warning("the outer lines' far range runs off the terrain (%.0f m of seabed beside a line, %.0f m range); "
                    "set apron_m to at least %.0f", room, settings.range_m, settings.apron_m + settings.range_m - room)

    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "lines").mkdir(exist_ok=True)
    (out_dir / "truth").mkdir(exist_ok=True)
    t0 = 1_700_000_000.0
    xtfs, npzs, truths = [], [], []
    for i, (start, end) in enumerate(progress(segments, desc="simulating lines", total=len(segments), unit="line")):
        track = line_track(start, end, ping_rate, motion, rng, t0, settings.turn_radius_m)
        t0 = float(track.time_s[-1]) + 60.0
        swath, truth = simulate_line(sampler, track, settings, sonar, rng, crs, out_dir / "lines" / f"line_{i:03d}.xtf",
                                     surface_rng, ping_rate)
        xtf_path = out_dir / "lines" / f"line_{i:03d}.xtf"
        npz_path = out_dir / "lines" / f"line_{i:03d}.npz"
        truth_path = out_dir / "truth" / f"line_{i:03d}.npz"
        write_xtf(swath, xtf_path)
        save_swath(swath, npz_path)
        with atomic_path(truth_path) as tmp, open(tmp, "wb") as handle:
            # Uncompressed: noise-like float truth barely compresses and zlib would dominate the run.
            np.savez(handle, format=np.array(TRUTH_FORMAT), **truth)
        xtfs.append(xtf_path)
        npzs.append(npz_path)
        truths.append(truth_path)
        log.info("line %d: %d pings", i, swath.n_pings)

    terrain_path = out_dir / "terrain.tif"
    write_terrain(terrain, crs, terrain_path)
    write_terrain(terrain, crs, out_dir / "backscatter.tif", band=terrain.backscatter, description="backscatter strength")
    seconds = time.perf_counter() - started
    manifest = {
        "generator": f"sssbathy {__version__}",
        "seed": seed,
        "crs": crs.to_string(),
        "settings": settings.model_dump(),
        "sonar": dataclasses.asdict(sonar),
        "ping_rate_hz": ping_rate,
        "lines": [p.name for p in xtfs],
        "terrain": terrain_path.name,
        "seconds": round(seconds, 2),
        **(extra_manifest or {}),
    }
    manifest_path = out_dir / "manifest.json"
    with atomic_path(manifest_path) as tmp:
        tmp.write_text(json.dumps(manifest, indent=2))
    return SimulatedSurvey(out_dir, crs, xtfs, npzs, truths, terrain_path, manifest_path, settings, seconds)


def sonar_depth(nadir_depth: np.ndarray, settings: SimSettings) -> np.ndarray:
    """Depth of the sonar below the surface at each ping, for the settings' platform."""
    # AUVs and towed sonars follow the seabed smoothly (a few seconds of lag).
    kernel = np.ones(31) / 31
    smoothed = np.convolve(np.pad(nadir_depth, 15, mode="edge"), kernel, mode="valid")
    if settings.platform == "auv":
        return np.maximum(smoothed - settings.auv_altitude_m, 0.5)
    if settings.platform == "towed":
        return np.maximum(np.minimum(settings.tow_depth_m, smoothed - settings.tow_min_altitude_m), 0.3)
    return np.full(nadir_depth.size, settings.draft_m)


def simulate_line(sampler: TerrainSampler, track: Track, settings: SimSettings, sonar: SonarSpec,
                  rng: np.random.Generator, crs: CRS, source: Path, surface_rng: np.random.Generator | None = None,
                  ping_rate_hz: float = 10.0) -> tuple[Swath, dict[str, np.ndarray]]:
    """One line: the recorded swath (navigation with its errors) and the per-pixel truth."""
    nadir_depth, _, _ = sampler.sample(track.x, track.y)
    nadir_depth = np.where(np.isfinite(nadir_depth), nadir_depth, np.nanmedian(nadir_depth))
    sensor_depth = sonar_depth(nadir_depth, settings)
    formed = form_line(sampler, track, sensor_depth, sonar, rng, surface_rng=surface_rng,
                       hull_mounted=settings.platform == "hull", ping_rate_hz=ping_rate_hz)
    altitude = nadir_depth - sensor_depth + rng.normal(0.0, settings.altimeter_noise_m, track.x.size)
    altitude[rng.random(track.x.size) < settings.altimeter_dropout] = np.nan
    n = track.x.size
    swath = Swath(
        source=source,
        port=formed.port,
        starboard=formed.starboard,
        time_s=track.time_s,
        x=track.nav_x,
        y=track.nav_y,
        heading_deg=track.nav_heading_deg,
        pitch_deg=track.pitch_deg,
        roll_deg=track.roll_deg,
        sensor_depth_m=sensor_depth,
        altitude_m=altitude,
        sound_speed_mps=np.full(n, 1500.0),
        slant_range_m=np.full(n, settings.range_m),
        crs=crs,
        frequency_hz=settings.frequency_hz,
    )
    if settings.dvl:
        swath.extra["dvl_range_m"] = dvl_ranges(sampler, track, sensor_depth, settings, rng)
    truth: dict[str, np.ndarray] = {
        "true_x": track.x, "true_y": track.y, "true_heading_deg": track.heading_deg,
        "nadir_depth_m": nadir_depth,
    }
    # Positions are stored as float32 offsets from the line's first true position (mm precision
    # over kilometres, and half the bytes of float64).
    truth["origin_xy"] = np.array([track.x[0], track.y[0]])
    for side in ("port", "starboard"):
        truth[f"{side}_depth_m"] = formed.truth_depth[side].astype(np.float32)
        truth[f"{side}_dx"] = (formed.truth_x[side] - track.x[0]).astype(np.float32)
        truth[f"{side}_dy"] = (formed.truth_y[side] - track.y[0]).astype(np.float32)
        truth[f"{side}_code"] = formed.truth_code[side]
    return swath, truth


def dvl_ranges(sampler: TerrainSampler, track: Track, sensor_depth: np.ndarray, settings: SimSettings,
               rng: np.random.Generator) -> np.ndarray:
    """Range along each of four Janus beams (45 deg mounting) to the terrain, plus noise; ``(pings, 4)``."""
    from sssbathy.sparse.dvl import beam_directions

    d = beam_directions(track.heading_deg, track.pitch_deg, track.roll_deg, settings.dvl_beam_angle_deg, 45.0)
    t = np.full(d.shape[:2], 10.0)
    for _ in range(30):  # fixed point: range at which the beam's depth equals the terrain depth there
        depth, _, _ = sampler.sample(track.x[:, None] + t * d[..., 0], track.y[:, None] + t * d[..., 1])
        t = (depth - sensor_depth[:, None]) / d[..., 2]
    return t + rng.normal(0.0, settings.dvl_noise_m, t.shape)


def write_terrain(terrain: Terrain, crs: CRS, path: Path, band: np.ndarray | None = None,
                  description: str = "depth below the water surface, positive down") -> None:
    """Write the terrain (or another of its planes) as a float32 GeoTIFF."""
    data = (terrain.depth_m if band is None else band).astype(np.float32)
    transform = Affine(terrain.cell_m, 0.0, terrain.x0, 0.0, -terrain.cell_m, terrain.y1)
    profile = dict(PROFILE, height=data.shape[0], width=data.shape[1], crs=crs, transform=transform)
    with atomic_path(path) as tmp:
        with rasterio.open(tmp, "w", **profile) as dst:
            dst.write(np.where(np.isfinite(data), data, NODATA), 1)
            dst.set_band_description(1, description)
            dst.set_band_unit(1, "m" if band is None else "1")


def load_truth(path: Path) -> dict[str, np.ndarray]:
    """Per-pixel truth of a simulated line, as written by :func:`simulate_survey`."""
    with np.load(path, allow_pickle=False) as data:
        truth = {key: data[key] for key in data.files if key != "format"}
    x0, y0 = truth["origin_xy"]
    for side in ("port", "starboard"):
        truth[f"{side}_x"] = truth[f"{side}_dx"] + x0
        truth[f"{side}_y"] = truth[f"{side}_dy"] + y0
    return truth
