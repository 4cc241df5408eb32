"""Synthetic seabeds: multi-scale relief, boulders, ripples and backscatter material patches.

The terrain is a regular north-up grid of depth below the water surface (metres, positive
down). It is built as the sum of:

- a base depth and large hills: spectrally shaped noise with a steep spectrum (wavelengths of
  tens to hundreds of metres), scaled so the depths span the preset's range;
- fractal roughness: ``1/k^beta`` noise (beta ~ 3.5), a few centimetres RMS;
- sand ripples: a sinusoid of 0.6-1.5 m wavelength and a few centimetres amplitude, only on
  sand patches;
- boulders: ellipsoidal caps of 0.3-2 m diameter standing 0.3-0.7 of their diameter above the
  bed, grouped into fields;
- material patches (mud, sand, gravel/rock) from thresholded smooth noise, each with its own
  backscatter strength; boulders are rock.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MUD, SAND, ROCK = 0, 1, 2
MATERIAL_NAMES = ("mud", "sand", "rock")


@dataclass(frozen=True)
class TerrainSpec:
    """What kind of seabed to generate.

    Attributes:
        min_depth_m, max_depth_m: depth range the large-scale relief spans.
        hill_scale_m: dominant wavelength of the large hills.
        roughness_rms_m: RMS of the fractal roughness.
        ripple_amplitude_m: ripple amplitude on sand (0 disables ripples).
        boulders_per_ha: mean boulder density over the area; ``boulder_clustering`` in [0, 1]
            concentrates them into fields.
        material_contrast: how different the backscatter strengths of the materials are (0: all
            the same, 1: mud 0.25, sand 0.6, rock 1.0).
    """

    min_depth_m: float
    max_depth_m: float
    hill_scale_m: float = 120.0
    roughness_rms_m: float = 0.03
    ripple_amplitude_m: float = 0.03
    ripple_wavelength_m: float = 1.0
    boulders_per_ha: float = 20.0
    boulder_clustering: float = 0.7
    flatness: float = 0.0
    material_contrast: float = 1.0


@dataclass
class Terrain:
    """A generated seabed on a north-up grid.

    ``depth_m[row, col]`` is the depth at easting ``x0 + (col + 0.5) * cell``, northing
    ``y1 - (row + 0.5) * cell``; ``backscatter`` is the material's backscatter strength (0-1).
    """

    depth_m: np.ndarray
    backscatter: np.ndarray
    material: np.ndarray
    x0: float
    y1: float
    cell_m: float

    @property
    def shape(self) -> tuple[int, int]:
        return (int(self.depth_m.shape[0]), int(self.depth_m.shape[1]))

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(west, south, east, north) in metres."""
        rows, cols = self.shape
        return (self.x0, self.y1 - rows * self.cell_m, self.x0 + cols * self.cell_m, self.y1)


def spectral_noise(shape: tuple[int, int], cell_m: float, beta: float, rng: np.random.Generator,
                   min_wavelength_m: float = 0.0, max_wavelength_m: float = np.inf) -> np.ndarray:
    """Zero-mean, unit-RMS Gaussian noise with power spectrum ``k^-beta`` between two wavelengths."""
    ky = np.fft.fftfreq(shape[0], d=cell_m)
    kx = np.fft.rfftfreq(shape[1], d=cell_m)
    k = np.hypot(ky[:, None], kx[None, :])
    with np.errstate(divide="ignore"):
        amplitude = np.where(k > 0, k ** (-beta / 2.0), 0.0)
    if min_wavelength_m > 0:
        amplitude[k > 1.0 / min_wavelength_m] = 0.0
    if np.isfinite(max_wavelength_m):
        amplitude[k < 1.0 / max_wavelength_m] = 0.0
    phase = rng.normal(size=k.shape) + 1j * rng.normal(size=k.shape)
    field = np.fft.irfft2(amplitude * phase, s=shape)
    std = field.std()
    return (field - field.mean()) / std if std > 0 else field


def _smooth_field(shape: tuple[int, int], cell_m: float, wavelength_m: float, rng: np.random.Generator) -> np.ndarray:
    # Coarse noise at the wavelength, upsampled: cheap smooth fields for large grids.
    step = max(1, int(wavelength_m / cell_m / 4))
    coarse_shape = (shape[0] // step + 3, shape[1] // step + 3)
    coarse = spectral_noise(coarse_shape, cell_m * step, 3.0, rng, min_wavelength_m=wavelength_m / 2)
    # Separable bilinear upsampling: along columns on the few coarse rows, then along rows.
    cols = (np.arange(shape[1]) + 0.5) / step
    c0 = cols.astype(int)
    fc = (cols - c0)[None, :]
    wide = coarse[:, c0] * (1 - fc) + coarse[:, c0 + 1] * fc
    rows = (np.arange(shape[0]) + 0.5) / step
    r0 = rows.astype(int)
    fr = (rows - r0)[:, None]
    return wide[r0] * (1 - fr) + wide[r0 + 1] * fr


def generate_terrain(spec: TerrainSpec, width_m: float, height_m: float, cell_m: float,
                     x0: float, y0: float, rng: np.random.Generator) -> Terrain:
    """Generate a terrain covering ``[x0, x0 + width] x [y0, y0 + height]`` at ``cell_m`` resolution."""
    shape = (int(np.ceil(height_m / cell_m)), int(np.ceil(width_m / cell_m)))
    hills = _smooth_field(shape, cell_m, spec.hill_scale_m, rng)
    hills = (hills - hills.min()) / max(np.ptp(hills), 1e-9)  # 0..1
    if spec.flatness > 0:
        # Mostly flat: compress the hills' middle so large areas sit near one depth.
        hills = 0.5 + (hills - 0.5) * (np.abs(hills - 0.5) * 2) ** spec.flatness
    depth = spec.min_depth_m + (spec.max_depth_m - spec.min_depth_m) * (1.0 - hills)
    depth += spec.roughness_rms_m * _smooth_field(shape, cell_m, 4.0, rng) * 0.7
    depth += spec.roughness_rms_m * spectral_noise(shape, cell_m, 3.5, rng, max_wavelength_m=8.0) * 0.7

    patches = _smooth_field(shape, cell_m, 60.0, rng)
    material = np.full(shape, SAND, dtype=np.uint8)
    material[patches < -0.5] = MUD
    material[patches > 0.8] = ROCK

    if spec.ripple_amplitude_m > 0:
        angle = rng.uniform(0, np.pi)
        yy, xx = np.mgrid[0 : shape[0], 0 : shape[1]] * cell_m
        wave = np.sin(2 * np.pi * (xx * np.cos(angle) + yy * np.sin(angle)) / spec.ripple_wavelength_m
                      + 0.3 * _smooth_field(shape, cell_m, 20.0, rng))
        sand_weight = np.clip((patches + 0.5) * 2.0, 0.0, 1.0) * np.clip((0.8 - patches) * 3.0, 0.0, 1.0)
        depth -= spec.ripple_amplitude_m * wave * sand_weight

    _add_boulders(depth, material, spec, cell_m, rng)

    contrast = spec.material_contrast
    strengths = 1.0 - contrast * (1.0 - np.array([0.25, 0.6, 1.0]))
    backscatter = strengths[material] * (1.0 + 0.15 * _smooth_field(shape, cell_m, 10.0, rng)).clip(0.5, 1.5)
    return Terrain(depth.astype(np.float32), backscatter.astype(np.float32), material, x0, y0 + shape[0] * cell_m, cell_m)


def _add_boulders(depth: np.ndarray, material: np.ndarray, spec: TerrainSpec, cell_m: float, rng: np.random.Generator) -> None:
    area_ha = depth.size * cell_m**2 / 1e4
    count = rng.poisson(spec.boulders_per_ha * area_ha)
    if count == 0:
        return
    rows, cols = depth.shape
    n_fields = max(1, int(area_ha / 2))
    centres = rng.uniform([0, 0], [rows, cols], size=(n_fields, 2))
    clustered = rng.random(count) < spec.boulder_clustering
    spread = 15.0 / cell_m
    pick = centres[rng.integers(0, n_fields, count)]
    pos = np.where(clustered[:, None], pick + rng.normal(0, spread, (count, 2)), rng.uniform([0, 0], [rows, cols], (count, 2)))
    diameters = np.exp(rng.uniform(np.log(0.3), np.log(2.0), count))
    heights = diameters * rng.uniform(0.3, 0.7, count)
    for (r, c), dia, h in zip(pos, diameters, heights):
        radius = dia / 2.0 / cell_m
        r0, r1 = int(max(0, r - radius - 1)), int(min(rows, r + radius + 2))
        c0, c1 = int(max(0, c - radius - 1)), int(min(cols, c + radius + 2))
        if r0 >= r1 or c0 >= c1:
            continue
        yy, xx = np.mgrid[r0:r1, c0:c1]
        rr = np.hypot(yy + 0.5 - r, xx + 0.5 - c) / radius
        inside = rr < 1.0
        cap = h * np.sqrt(np.clip(1.0 - rr**2, 0.0, None))
        base = depth[r0:r1, c0:c1]
        bed = np.median(base[inside]) if inside.any() else base.mean()
        top = np.where(inside, bed - cap, base)
        depth[r0:r1, c0:c1] = np.minimum(base, top)
        material[r0:r1, c0:c1][inside] = ROCK
