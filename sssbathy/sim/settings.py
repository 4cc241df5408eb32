"""Simulation settings, the named presets, and domain randomisation."""

from __future__ import annotations

from typing import Any, Literal, get_args

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from sssbathy.errors import ConfigError


def _f(default: Any, description: str, unit: str = "-", **kw: Any) -> Any:
    return Field(default, description=description, json_schema_extra={"unit": unit}, **kw)


class SimSettings(BaseModel):
    """Everything ``sssbathy simulate`` models; every field is switchable from the command line."""

    model_config = ConfigDict(extra="forbid")

    # area and terrain
    width_m: float = _f(200.0, "east-west extent of the surveyed area (the terrain adds apron_m on each side)", "m", gt=0)
    height_m: float = _f(200.0, "north-south extent of the surveyed area (the terrain adds apron_m on each side)", "m", gt=0)
    apron_m: float = _f(
        0.0, "seabed simulated beyond the surveyed area on every side, so that the outer lines' far range sees seabed "
        "rather than the end of the terrain (no real seabed ends); at least the ground range the sonar reaches", "m", ge=0)
    cell_m: float = _f(0.1, "terrain grid resolution", "m", gt=0)
    origin_lon: float = _f(11.80, "longitude of the surveyed area's south-west corner", "deg")
    origin_lat: float = _f(57.60, "latitude of the surveyed area's south-west corner", "deg")
    min_depth_m: float = _f(9.0, "shallowest depth of the large-scale relief", "m", gt=0)
    max_depth_m: float = _f(25.0, "deepest depth of the large-scale relief", "m", gt=0)
    hill_scale_m: float = _f(120.0, "dominant wavelength of the hills", "m", gt=0)
    flatness: float = _f(0.0, "0 rolling hills; larger values flatten most of the area", "-", ge=0)
    roughness_rms_m: float = _f(0.03, "RMS of the fractal roughness", "m", ge=0)
    ripple_amplitude_m: float = _f(0.03, "sand-ripple amplitude (0: no ripples)", "m", ge=0)
    ripple_wavelength_m: float = _f(1.0, "sand-ripple wavelength", "m", gt=0)
    boulders_per_ha: float = _f(30.0, "mean boulder density (boulders 0.3-2 m)", "1/ha", ge=0)
    boulder_clustering: float = _f(0.7, "share of boulders placed in fields", "-", ge=0, le=1)
    material_contrast: float = _f(1.0, "backscatter difference between mud, sand and rock", "-", ge=0, le=1)
    # survey
    lines: int = _f(4, "number of main survey lines (lawn-mower)", "lines", ge=0)
    line_spacing_m: float = _f(30.0, "distance between main lines", "m", gt=0)
    line_direction_deg: float = _f(0.0, "direction of the main lines, clockwise from grid north", "deg")
    crossing_lines: int = _f(1, "number of lines orthogonal to the main lines", "lines", ge=0)
    crossing_spacing_m: float = _f(40.0, "distance between crossing lines", "m", gt=0)
    margin_m: float = _f(10.0, "distance from the surveyed area's edge where lines end", "m", ge=0)
    turn_radius_m: float = _f(0.0, "record a half-circle turn of this radius after each line (0: no turns)", "m", ge=0)
    platform: Literal["hull", "towed", "auv"] = _f(
        "hull", "hull-mounted sonar at a fixed draft, a towed sonar at a set depth, or an AUV at a fixed altitude")
    draft_m: float = _f(0.5, "sonar depth below the surface of a hull-mounted sonar", "m", ge=0)
    tow_depth_m: float = _f(
        10.0, "depth a towed sonar is flown at (it is raised to stay tow_min_altitude_m above the smoothed seabed)", "m", gt=0)
    tow_min_altitude_m: float = _f(2.0, "least altitude of a towed sonar above the smoothed seabed", "m", gt=0)
    auv_altitude_m: float = _f(6.0, "altitude an AUV holds above the seabed", "m", gt=0)
    speed_mps: float = _f(1.5, "vehicle speed", "m/s", gt=0)
    speed_variation: float = _f(0.05, "relative RMS of slow speed changes", "-", ge=0)
    heading_wander_deg: float = _f(2.0, "RMS of the slow heading wander", "deg", ge=0)
    pitch_rms_deg: float = _f(1.0, "RMS pitch", "deg", ge=0)
    roll_rms_deg: float = _f(1.5, "RMS roll", "deg", ge=0)
    nav_offset_m: float = _f(0.2, "RMS constant navigation error per line (between-line error)", "m", ge=0)
    nav_walk: float = _f(0.02, "navigation random walk: RMS drift after t seconds is nav_walk x sqrt(t/s)", "m", ge=0)
    nav_noise_m: float = _f(0.02, "RMS white navigation noise per ping", "m", ge=0)
    heading_noise_deg: float = _f(0.2, "RMS noise of the recorded heading", "deg", ge=0)
    altimeter_noise_m: float = _f(0.03, "RMS altimeter noise", "m", ge=0)
    altimeter_dropout: float = _f(0.02, "share of pings with no altimeter reading", "-", ge=0, le=1)
    dvl: bool = _f(False, "simulate a four-beam Janus DVL and store its beam ranges in the npz lines")
    dvl_beam_angle_deg: float = _f(30.0, "DVL beam angle from vertical", "deg", gt=0, lt=90)
    dvl_noise_m: float = _f(0.02, "RMS noise of a DVL beam range", "m", ge=0)
    # sonar
    range_m: float = _f(50.0, "slant range per side", "m", gt=0)
    samples: int = _f(1024, "samples per side", "samples", ge=16)
    frequency_hz: float = _f(400_000.0, "centre frequency (sets the absorption)", "Hz", gt=0)
    ping_rate_fraction: float = _f(0.9, "ping rate as a share of the maximum c / 2R", "-", gt=0, le=1)
    beam_tilt_deg: float = _f(15.0, "depression of the vertical beam axis below horizontal", "deg")
    beam_width_deg: float = _f(50.0, "vertical half-power beam width", "deg", gt=0)
    scatter_exponent: float = _f(2.0, "exponent n of the cos^n scattering law (2 = Lambert)", "-", gt=0)
    specular_strength: float = _f(0.5, "strength of the specular term near normal incidence", "-", ge=0)
    specular_width_deg: float = _f(6.0, "angular width of the specular term", "deg", gt=0)
    tvg_error: float = _f(0.1, "amplitude of the residual time-varying-gain error", "-", ge=0)
    looks: float = _f(4.0, "speckle looks (1: fully developed speckle)", "-", gt=0)
    # the families of image formation (docs/simulator.md, "Families")
    scattering_law: Literal["lambert", "lommel_seeliger", "rough_interface", "mixture"] = _f(
        "lambert", "seabed scattering law: cos^n (scatter_exponent; 2 is Lambert), Lommel-Seeliger, a rough "
        "interface (facet lobe + small-scale roughness), or a mixture of cos^n and the rough interface")
    facet_slope_deg: float = _f(8.0, "rough_interface / mixture: RMS facet slope of the Kirchhoff lobe", "deg", gt=0, lt=45)
    grazing_exponent: float = _f(1.5, "rough_interface / mixture: exponent of sin(grazing) of the small-scale roughness",
                                 "-", gt=0)
    mixture_weight: float = _f(0.5, "mixture: share of the rough interface", "-", ge=0, le=1)
    beam_pattern: Literal["gaussian", "sinc", "cosine"] = _f(
        "gaussian", "vertical beam pattern: gaussian (no side lobes), sinc (uniform aperture, side lobes 13 dB down), "
        "cosine (tapered aperture, 23 dB)")
    tvg_law: Literal["matched", "20log", "40log", "agc"] = _f(
        "matched", "time-varying gain: matched to spreading and absorption, 20log (image darkens with range), 40log "
        "(brightens), or matched then automatic gain control per ping")
    speckle: Literal["rayleigh", "k_distributed"] = _f(
        "rayleigh", "speckle: gamma with `looks` looks, or that times a gamma texture (K-distributed, k_shape)")
    k_shape: float = _f(2.0, "k_distributed: shape of the texture (small: heavy-tailed, bright outliers)", "-", gt=0)
    noise_level: float = _f(0.02, "electronic noise relative to the median seabed return", "-", ge=0)
    # the sea surface (sssbathy.sim.surface)
    surface_echo: float = _f(
        0.0, "level of the sea-surface echo at slant range twice the sonar depth, relative to the median seabed "
        "return (0: no surface echo)", "-", ge=0)
    sea_state: float = _f(2.0, "Douglas sea state 0-6: the surface echo's band length, waves and fluctuation", "-", ge=0, le=6)
    surface_looks: float = _f(1.0, "speckle looks of the surface echo (1: fully developed speckle)", "-", gt=0)
    multipath: float = _f(0.0, "level of the surface-bounced seabed echo relative to the direct one (0: none)", "-", ge=0)
    near_blanking_m: float = _f(0.0, "slant range before which samples are recorded as zero (receiver blanking)", "m", ge=0)
    randomize: bool = _f(False, "draw the sonar and seabed parameters per survey (domain randomisation)")


PRESETS: dict[str, dict[str, Any]] = {
    # Rocky archipelago-like survey: 9-25 m, hills, boulder fields (the paper's Dataset 1).
    "gothenburg": dict(width_m=300.0, height_m=300.0, min_depth_m=9.0, max_depth_m=25.0, hill_scale_m=120.0,
                       boulders_per_ha=40.0, lines=10, line_spacing_m=25.0, crossing_lines=2, crossing_spacing_m=100.0),
    # Lake-like survey: 10-14 m, mostly flat, a few boulders, 0.16 km^2 (the paper's Dataset 2).
    "flat-lake": dict(width_m=400.0, height_m=400.0, min_depth_m=10.0, max_depth_m=14.0, hill_scale_m=200.0,
                      flatness=2.0, boulders_per_ha=3.0, ripple_amplitude_m=0.02, lines=18, line_spacing_m=20.0,
                      crossing_lines=18, crossing_spacing_m=20.0),
    # Small and quick, for tests and the docs.
    "tiny": dict(width_m=80.0, height_m=80.0, cell_m=0.1, min_depth_m=8.0, max_depth_m=12.0, hill_scale_m=60.0,
                 boulders_per_ha=200.0, lines=2, line_spacing_m=20.0, crossing_lines=1, crossing_spacing_m=20.0,
                 range_m=20.0, samples=256, margin_m=10.0),
}

# Domain randomisation: per survey, each parameter is drawn uniformly (log-uniformly where marked)
# from these ranges, which span what real sidescans and seabeds show.
RANDOM_RANGES: dict[str, tuple[float, float, str]] = {
    "scatter_exponent": (1.0, 3.5, "uniform"),
    "specular_strength": (0.0, 1.5, "uniform"),
    "specular_width_deg": (3.0, 12.0, "uniform"),
    "beam_tilt_deg": (5.0, 25.0, "uniform"),
    "beam_width_deg": (40.0, 60.0, "uniform"),
    "tvg_error": (0.0, 0.3, "uniform"),
    "looks": (1.0, 8.0, "log"),
    "noise_level": (0.005, 0.1, "log"),
    "material_contrast": (0.2, 1.0, "uniform"),
    "frequency_hz": (300_000.0, 900_000.0, "log"),
    "range_m": (30.0, 75.0, "uniform"),
    "auv_altitude_m": (3.0, 10.0, "uniform"),
    "draft_m": (0.3, 2.0, "uniform"),
    # Drawn after the ones above, so that those draws stay what they were before these existed.
    "tow_depth_m": (1.0, 30.0, "log"),
    "surface_echo": (0.05, 1.0, "log"),
    "sea_state": (0.0, 6.0, "uniform"),
    "multipath": (0.0, 0.3, "uniform"),
    "near_blanking_m": (0.0, 1.5, "uniform"),
}
# The platform is drawn after those, from these (hull-mounted, towed and AUV surveys alike).
RANDOM_PLATFORMS = ("hull", "towed", "auv")
# Then the families of image formation, each family equally likely (the choices are the fields'
# own, default first), and their own parameters.
RANDOM_FAMILIES: dict[str, tuple[str, ...]] = {
    name: get_args(SimSettings.model_fields[name].annotation) for name in ("scattering_law", "beam_pattern", "tvg_law", "speckle")
}
RANDOM_FAMILY_RANGES: dict[str, tuple[float, float, str]] = {
    "facet_slope_deg": (3.0, 15.0, "uniform"),
    "grazing_exponent": (0.5, 4.0, "uniform"),
    "mixture_weight": (0.2, 0.8, "uniform"),
    "k_shape": (0.5, 10.0, "log"),
}


def resolve_settings(preset: str | None, overrides: dict[str, Any], seed: int) -> tuple[SimSettings, dict[str, Any]]:
    """Settings from a preset plus overrides, randomised if asked; also returns what was drawn."""
    base: dict[str, Any] = {}
    if preset:
        if preset not in PRESETS:
            raise ConfigError(f"unknown preset {preset!r}; choose one of {', '.join(PRESETS)}")
        base.update(PRESETS[preset])
    unknown = [k for k in overrides if k not in SimSettings.model_fields]
    if unknown:
        import difflib

        hints = [f"{k}" + (f" (did you mean {m[0]!r}?)" if (m := difflib.get_close_matches(k, SimSettings.model_fields, 1)) else "") for k in unknown]
        raise ConfigError(f"unknown simulation setting {', '.join(hints)}")
    base.update(overrides)
    try:
        settings = SimSettings(**base)
    except Exception as error:  # pydantic ValidationError: one line per problem
        raise ConfigError(f"invalid simulation settings: {error}") from error
    drawn: dict[str, Any] = {}
    if settings.randomize:
        rng = np.random.default_rng([seed, 7])
        for name, (lo, hi, kind) in RANDOM_RANGES.items():
            if name in overrides:
                continue  # what the user set explicitly is kept
            value = float(np.exp(rng.uniform(np.log(lo), np.log(hi)))) if kind == "log" else float(rng.uniform(lo, hi))
            drawn[name] = value
        if "platform" not in overrides:
            drawn["platform"] = RANDOM_PLATFORMS[int(rng.integers(len(RANDOM_PLATFORMS)))]
        for name, choices in RANDOM_FAMILIES.items():
            pick = choices[int(rng.integers(len(choices)))]  # drawn whether or not overridden: the stream stays the same
            if name not in overrides:
                drawn[name] = pick
        for name, (lo, hi, kind) in RANDOM_FAMILY_RANGES.items():
            value = float(np.exp(rng.uniform(np.log(lo), np.log(hi)))) if kind == "log" else float(rng.uniform(lo, hi))
            if name not in overrides:
                drawn[name] = value
        settings = settings.model_copy(update=drawn)
    return settings, drawn
