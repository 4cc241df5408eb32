"""Synthetic survey lines with known truth, shared by the tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import shapely
from pyogrio.raw import read
from pyproj import CRS

from sssbathy.sim.settings import resolve_settings
from sssbathy.sim.simulate import simulate_survey
from sssbathy.swath import Swath

UTM33 = CRS.from_epsg(32633)


def flat_swath(
    *,
    pings: int = 50,
    samples: int = 200,
    slant_range_m: float = 40.0,
    altitude_m: float = 10.0,
    sensor_depth_m: float = 5.0,
    heading_deg: float = 0.0,
    pitch_deg: float = 0.0,
    speed_mps: float = 1.0,
    ping_rate_hz: float = 4.0,
    x0: float = 500_000.0,
    y0: float = 6_400_000.0,
    crs: CRS = UTM33,
    source: str = "synthetic.npz",
) -> Swath:
    """A straight line at constant heading over a flat seabed at ``sensor_depth + altitude``."""
    t = np.arange(pings) / ping_rate_hz
    heading = np.radians(heading_deg)
    x = x0 + np.sin(heading) * speed_mps * t
    y = y0 + np.cos(heading) * speed_mps * t
    rng = np.random.default_rng(0)
    intensity = rng.integers(100, 4000, size=(pings, samples), dtype=np.uint16)
    return Swath(
        source=Path(source),
        port=intensity,
        starboard=intensity[:, ::-1].copy(),
        time_s=1.7e9 + t,
        x=x,
        y=y,
        heading_deg=np.full(pings, heading_deg),
        pitch_deg=np.full(pings, pitch_deg),
        roll_deg=np.zeros(pings),
        sensor_depth_m=np.full(pings, sensor_depth_m),
        altitude_m=np.full(pings, altitude_m),
        sound_speed_mps=np.full(pings, 1500.0),
        slant_range_m=np.full(pings, slant_range_m),
        crs=crs,
        frequency_hz=400_000.0,
    )


def read_layer(path: Path, layer: str | None = None) -> tuple[str, list, dict[str, np.ndarray]]:
    """A vector layer read back through GDAL (pyogrio): its CRS (WKT or name), shapely geometries and attributes."""
    meta, _, geometry, fields = read(str(path), layer=layer)
    return meta["crs"], list(shapely.from_wkb(geometry)), dict(zip(meta["fields"], fields))


def crossing_survey(root: Path, resolution_m: float, writers: list[str]) -> Path:
    """The tiny preset with three lines and a crossing line (seed 5) in ``root``, and ``root/pipeline.yaml``:
    readers.npz, sparse.altimeter, estimators.sparse_interp and the given writer lines (YAML flow mappings)."""
    settings, _ = resolve_settings("tiny", {"lines": 3, "crossing_lines": 1}, seed=5)
    simulate_survey(settings, root, seed=5)
    (root / "pipeline.yaml").write_text(
        "version: 1\ncrs: auto\nreader: {type: readers.npz, options: {paths: [lines/*.npz]}}\n"
        "sparse_depth: {type: sparse.altimeter}\nestimator: {type: estimators.sparse_interp}\n"
        f"grid: {{resolution_m: {resolution_m}}}\nwriters:\n" + "".join(f"  - {w}\n" for w in writers))
    return root


def flat_xtf_pipeline(xtf: Path, *writers: str) -> str:
    """A pipeline document for one XTF file through the flat-seabed estimator (fast, deterministic)
    on this process, with ``writers`` (each a YAML flow mapping, e.g. ``{type: writers.geotiff, ...}``)."""
    lines = "".join(f"  - {writer}\n" for writer in writers)
    return (f"version: 1\ncrs: auto\nreader: {{type: readers.xtf, options: {{paths: ['{xtf}']}}}}\n"
            "sparse_depth: {type: sparse.altimeter}\nestimator: {type: estimators.flat}\nfuser: {type: fusers.weighted}\n"
            f"grid: {{resolution_m: 0.5}}\nexecution: {{executor: local}}\nwriters:\n{lines}")

