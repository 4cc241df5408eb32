"""Vertical beam patterns of the sidescan transducer: one-way intensity against the angle off the beam axis.

``gaussian``
    ``2^(-(x / (w/2))^2)``, ``x`` the angle off the axis and ``w`` the half-power width: a smooth
    main lobe with no side lobes (the simulator's pattern since it began).
``sinc``
    A uniformly excited line aperture: ``(sin u / u)^2`` with ``u = U x / (w/2)``, ``U = 1.39156``
    so that the intensity is one half at ``x = w/2``. Its first side lobes lie 13.3 dB down, at
    ``u = 4.49``, and its nulls at ``u = k pi``: a sonar that sees the seabed under the track
    through a side lobe, and not at all at a null.
``cosine``
    A cosine-tapered aperture: field ``cos u / (1 - (2u/pi)^2)`` with ``u = U x / (w/2)``, ``U =
    1.86762`` for half power at ``w/2``; side lobes 23 dB down: between the two.

The pattern is applied two-way (squared) in :mod:`sssbathy.sim.sonar`.
"""

from __future__ import annotations

import numpy as np

BEAM_PATTERNS = ("gaussian", "sinc", "cosine")
SINC_HALF_POWER_U = 1.39156
COSINE_HALF_POWER_U = 1.86762


def beam_intensity(pattern: str, off_axis_rad: np.ndarray, width_rad: float) -> np.ndarray:
    """One-way intensity (1 on the axis) at ``off_axis_rad`` for a half-power width ``width_rad``."""
    x = np.asarray(off_axis_rad, dtype=np.float64) / (width_rad / 2.0)
    if pattern == "gaussian":
        return 2.0 ** (-(x**2))
    if pattern == "sinc":
        u = SINC_HALF_POWER_U * x
        return np.sinc(u / np.pi) ** 2  # numpy's sinc is sin(pi t) / (pi t)
    if pattern == "cosine":
        u = COSINE_HALF_POWER_U * x
        denominator = 1.0 - (2.0 * u / np.pi) ** 2
        near_pole = np.abs(denominator) < 1e-9
        field = np.where(near_pole, np.pi / 4.0, np.cos(u) / np.where(near_pole, 1.0, denominator))
        return field**2
    raise ValueError(f"beam pattern must be one of {', '.join(BEAM_PATTERNS)}, not {pattern!r}")
