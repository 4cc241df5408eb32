"""What the receiver does to the seabed echo: the time-varying gain law and the speckle.

Gain laws (``tvg_law``), on top of the smooth residual error ``tvg_error`` of :mod:`sssbathy.sim.sonar`:

``matched``
    ``r^3 10^(2 alpha r / 10)``: spreading (``r^-4`` two-way, times a footprint ``~ r``) and
    absorption compensated exactly, the simulator's law since it began.
``20log``
    ``r^2 10^(2 alpha r / 10)``, a gain that assumes cylindrical spreading: the image darkens
    with range as ``1/r``.
``40log``
    ``r^4 10^(2 alpha r / 10)``, a gain that ignores the footprint's growth: the image brightens
    with range as ``r``.
``agc``
    ``matched``, then each ping divided by its own running mean over a tenth of the range
    (automatic gain control, as many sonars apply by default): the range trend is gone, and so is
    much of the contrast of large features.

The uncompensated laws are scaled to the matched one at half the range, so that the overall
level stays; ``agc`` is scaled so that each ping keeps its median.

Speckle (``speckle``), multiplying the intensity:

``rayleigh``
    Gamma-distributed with ``looks`` looks and mean 1 (``looks = 1``: the exponential intensity
    of fully developed speckle, Rayleigh amplitude).
``k_distributed``
    That times a gamma texture of shape ``k_shape`` and mean 1: the K distribution of a seabed
    whose scatterers are few or clumped (heavy-tailed: small ``k_shape`` makes more bright
    outliers; large tends to ``rayleigh``). Variance of the intensity:
    ``(1 + 1/looks)(1 + 1/k_shape) - 1``.
"""

from __future__ import annotations

import numpy as np

from sssbathy.intensity import running_mean

TVG_LAWS = ("matched", "20log", "40log", "agc")
SPECKLE_MODELS = ("rayleigh", "k_distributed")
AGC_WINDOW = 0.1


def tvg_gain(law: str, r_bins: np.ndarray, alpha_db_per_m: float, range_m: float) -> np.ndarray:
    """Gain per range bin of ``law`` (``agc``: the matched gain; :func:`apply_agc` does the rest)."""
    absorption = 10 ** (2 * alpha_db_per_m * r_bins / 10.0)
    matched = r_bins**3 * absorption
    if law in ("matched", "agc"):
        return matched
    power = {"20log": 2.0, "40log": 4.0}.get(law)
    if power is None:
        raise ValueError(f"TVG law must be one of {', '.join(TVG_LAWS)}, not {law!r}")
    half = 0.5 * range_m
    return r_bins**power * absorption * half ** (3.0 - power)


def apply_agc(image: np.ndarray) -> np.ndarray:
    """Each ping divided by its running mean over ``AGC_WINDOW`` of the range, keeping its median level."""
    n = image.shape[1]
    window = max(3, int(round(AGC_WINDOW * n)) | 1)
    level = running_mean(image, window, axis=1)
    out = image / np.maximum(level, 1e-12 * max(float(np.max(level)), 1e-300))
    before = np.median(image, axis=1, keepdims=True)
    after = np.median(out, axis=1, keepdims=True)
    return out * np.where(after > 0, before / np.where(after > 0, after, 1.0), 0.0)


def speckle(model: str, looks: float, k_shape: float, shape: tuple[int, ...], rng: np.random.Generator) -> np.ndarray:
    """Multiplicative speckle of mean 1 (module docs). ``rayleigh`` draws exactly what the simulator always drew."""
    field = rng.gamma(looks, 1.0 / looks, shape)
    if model == "rayleigh":
        return field
    if model == "k_distributed":
        return field * rng.gamma(k_shape, 1.0 / k_shape, shape)
    raise ValueError(f"speckle model must be one of {', '.join(SPECKLE_MODELS)}, not {model!r}")
