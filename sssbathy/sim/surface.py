"""The sea surface in a sidescan waterfall: its echo, the surface-bounced seabed, near-range blanking.

A sonar at depth ``d`` below a flat sea surface sees the surface through the upper part of its
beam and its side lobes. The nearest surface point is straight above, so the **surface echo**
starts at slant range ``r = d`` whatever the vehicle's attitude, and goes on outward as
reverberation from surface points further away, at grazing angle ``g = asin(d / r)``. The
surface scatters like a rough interface with a Lambert-type law in its incidence angle: after the
time-varying gain a range bin at ``r`` collects surface area ``dr * r / a`` (``a = sqrt(r^2 -
d^2)``, the horizontal distance), so its mean level is

    S(r) = level * [(d / r)^n * r / a] / [0.5^n * 2 / sqrt(3)]        for r >= d, 0 before,

normalised so that ``level`` is the mean at ``r = 2 d`` (grazing 30 deg), in units of the median
seabed return. A rougher sea scatters more at low grazing angles: a lower ``n`` gives a longer
band. The surface moves with the waves: the distance to it varies from ping to ping by the
wave elevation not followed by the sonar (:func:`wave_elevation`, one series per line: both
sides' nearest surface point is the one straight above), and each side's echo has its own, fully
developed speckle and a ping-to-ping level fluctuation. Each bin gets the mean of ``S`` over its range interval;
with ``r = d sec(phi)`` that mean is ``level' * d / dr * integral cos^(n-2)(phi) dphi`` over the
bin's ``phi`` interval, finite at the onset.

The **surface-bounced seabed** (multipath): sound that goes sonar -> surface -> seabed and back
directly (or the reverse) travels ``r1 + r2``, with ``r2`` the range from the sonar's mirror image
``d`` above the surface, and appears at the apparent slant range ``(r1 + r2) / 2``. Under the
track that is ``((D - d) + (D + d)) / 2 = D``, the water depth: a weaker copy of the seabed echo
that begins at the water depth. It is added in :func:`sssbathy.sim.sonar.form_line` as
``multipath`` times the seabed energy, scaled so that after the gain its level is that share of
the direct echo's.

**Near-range blanking**: samples nearer than ``blanking_m`` are recorded as zero, as sonars that
blank (or delay) their receiver do.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Significant wave height (m) at Douglas sea states 0-6 (middle of each band); the RMS surface
# elevation is a quarter of it.
SEA_STATE_HS_M = (0.0, 0.05, 0.3, 0.875, 1.875, 3.25, 5.0)
# Share of the wave elevation a hull-mounted sonar does not follow (it rides the waves).
HULL_WAVE_COUPLING = 0.2
# Peak period of a fully developed sea per square root of its significant wave height (s / m^0.5):
# the Pierson-Moskowitz relations Hs = 0.21 U^2 / g and omega_p = 0.877 g / U give 4.99.
PEAK_PERIOD_PER_ROOT_HS = 5.0


@dataclass(frozen=True)
class SurfaceSpec:
    """The sea surface's part of the image (module docs); ``level`` 0 turns the echo off."""

    level: float = 0.0
    sea_state: float = 2.0
    looks: float = 1.0
    multipath: float = 0.0
    blanking_m: float = 0.0

    @property
    def exponent(self) -> float:
        """Grazing-angle exponent ``n`` of the surface's scattering law: 3 for a calm sea, about 1 at sea state 6."""
        return 3.0 / (1.0 + 0.3 * self.sea_state)

    @property
    def fluctuation(self) -> float:
        """Standard deviation of the per-ping log level of the surface echo."""
        return 0.2 + 0.1 * self.sea_state

    @property
    def significant_wave_height_m(self) -> float:
        """Significant wave height at this sea state (``SEA_STATE_HS_M``, interpolated between states)."""
        return float(np.interp(self.sea_state, np.arange(len(SEA_STATE_HS_M)), SEA_STATE_HS_M))

    def wave_rms_m(self, hull_mounted: bool) -> float:
        """RMS change of the distance from the sonar to the surface, from ping to ping."""
        return self.significant_wave_height_m / 4.0 * (HULL_WAVE_COUPLING if hull_mounted else 1.0)

    @property
    def peak_period_s(self) -> float:
        """Peak period of the waves (Pierson-Moskowitz, fully developed): 2.7, 4.7, 6.8, 9.0 s at sea states 2-5."""
        return PEAK_PERIOD_PER_ROOT_HS * np.sqrt(self.significant_wave_height_m)


def wave_elevation(n_pings: int, ping_rate_hz: float, rms_m: float, peak_period_s: float,
                   rng: np.random.Generator) -> np.ndarray:
    """Surface elevation above the sonar per ping (m): a Gaussian sea with a Pierson-Moskowitz spectrum.

    ``S(f) ~ f^-5 exp(-1.25 (f_p / f)^4)`` with ``f_p = 1 / peak_period_s``: a narrow band of
    periods around the peak (half the energy at 0.7-1.0 times ``peak_period_s``), so the elevation
    rises and falls every few seconds as real waves do, not a slow drift. Drawn as random complex
    amplitudes on the spectrum and inverse-transformed, over at least 20 peak periods so that a
    short line still gets waves of the right period; scaled so that the expected RMS is ``rms_m``
    (a short line's own RMS scatters around it, as a real one's does). Wave periods, not the
    encounter periods a moving vehicle sees: those differ by ``k U cos(beta)`` in angular
    frequency (wavenumber ``k``, speed ``U``, heading to the waves ``beta``), up to 19 % at the
    peak of sea state 4 and 2 m/s, 47 % at sea state 2's.
    """
    if n_pings == 0 or rms_m <= 0 or peak_period_s <= 0:
        return np.zeros(n_pings)
    n = max(n_pings, int(np.ceil(20.0 * peak_period_s * ping_rate_hz)))
    f = np.fft.rfftfreq(n, 1.0 / ping_rate_hz)[1:]
    spectrum = f**-5.0 * np.exp(-1.25 * (f * peak_period_s) ** -4.0)
    if n % 2 == 0:
        spectrum[-1] = 0.0  # the Nyquist bin has no imaginary part; a sea has nothing there anyway
    amplitude = np.sqrt(spectrum)
    coefficients = np.zeros(f.size + 1, dtype=np.complex128)
    coefficients[1:] = amplitude * (rng.normal(size=f.size) + 1j * rng.normal(size=f.size))
    # irfft's interior bin k adds (2 / n) Re(X_k e^(i theta)), variance 4 |a_k|^2 / n^2.
    expected_rms = 2.0 * np.sqrt(np.sum(spectrum)) / n
    return np.fft.irfft(coefficients, n)[:n_pings] * (rms_m / expected_rms)


def surface_shape(bin_lo: np.ndarray, bin_hi: np.ndarray, depth_m: np.ndarray, exponent: float, steps: int = 16) -> np.ndarray:
    """Mean of the normalised surface law over each range interval ``[bin_lo, bin_hi)``.

    ``depth_m`` is the distance to the surface per ping (``(pings,)``), the bins are ``(bins,)``;
    returns ``(pings, bins)``, 0 for bins that end before the surface. The value is 1 at ``r = 2 d``
    for a narrow bin (the module docs' normalisation).
    """
    d = np.maximum(np.asarray(depth_m, dtype=np.float64), 1e-3)[:, None]
    lo, hi = bin_lo[None, :], bin_hi[None, :]
    phi_lo = np.arccos(np.clip(d / np.maximum(lo, 1e-9), 0.0, 1.0))
    phi_hi = np.arccos(np.clip(d / np.maximum(hi, 1e-9), 0.0, 1.0))
    # Midpoint rule in phi: cos^(n-2) is smooth inside one bin's phi interval.
    t = (np.arange(steps) + 0.5) / steps
    phi = phi_lo[..., None] + (phi_hi - phi_lo)[..., None] * t
    integral = (phi_hi - phi_lo) * np.mean(np.cos(phi) ** (exponent - 2.0), axis=-1)
    norm = 0.5**exponent * 2.0 / np.sqrt(3.0)
    return d * integral / (hi - lo) / norm


def surface_echo(n_bins: int, dr: float, surface_distance_m: np.ndarray, spec: SurfaceSpec, reference: float,
                 rng: np.random.Generator) -> np.ndarray:
    """The surface echo of one side of a line, in image units (after the gain), ``(pings, bins)``.

    ``surface_distance_m`` is, per ping, the distance from the sonar up to the surface: its depth
    plus the :func:`wave_elevation` it does not follow, the same for both sides. ``reference`` is
    the median seabed return the level is relative to. Draws, in order: the per-ping
    fluctuation, the speckle.
    """
    n_pings = len(surface_distance_m)
    if spec.level <= 0 or n_pings == 0:
        return np.zeros((n_pings, n_bins))
    distance = np.maximum(np.asarray(surface_distance_m, dtype=np.float64), 0.05)
    edges = np.arange(n_bins + 1) * dr
    shape = surface_shape(edges[:-1], edges[1:], distance, spec.exponent)
    sigma = spec.fluctuation
    per_ping = np.exp(rng.normal(-0.5 * sigma**2, sigma, n_pings))[:, None]  # mean 1
    speckle = rng.gamma(spec.looks, 1.0 / spec.looks, shape.shape)
    return spec.level * reference * shape * per_ping * speckle


def multipath_range(direct_range_m: np.ndarray, along_m: np.ndarray, ground_m: np.ndarray, seabed_depth_m: np.ndarray,
                    sonar_depth_m: np.ndarray) -> np.ndarray:
    """Apparent slant range of the once surface-bounced path to a seabed point (module docs)."""
    mirrored = np.sqrt(ground_m**2 + along_m**2 + (seabed_depth_m + sonar_depth_m) ** 2)
    return 0.5 * (direct_range_m + mirrored)


def blank_near_range(image: np.ndarray, dr: float, blanking_m: float) -> None:
    """Zero, in place, the samples whose range interval starts before ``blanking_m``."""
    if blanking_m > 0:
        image[:, : int(np.ceil(blanking_m / dr))] = 0
