"""Seabed scattering laws: backscatter strength against the local incidence angle.

Each law gives the backscatter of a unit area of seabed at local incidence angle ``theta``
(between the ray and the terrain normal; grazing angle ``g = 90 deg - theta``), before the
material's strength and the specular term of :mod:`sssbathy.sim.sonar` multiply and add to it:

``lambert``
    ``cos^n theta``, the exponent ``n`` from ``scatter_exponent`` (2 is Lambert's law). The
    simulator's law since it began, kept unnormalised so that surveys made with it stay as they were.
``lommel_seeliger``
    The Lommel-Seeliger law of a single-scattering layer (a soft, particulate bed: mud, ooze).
    Its bidirectional reflectance ``w/(4 pi) mu0/(mu0 + mu)`` seen monostatically (``mu0 = mu =
    cos theta``) gives a backscatter per unit area proportional to ``cos theta``: it falls off far
    more slowly towards grazing than Lambert's.
``rough_interface``
    A rough fluid-sediment interface as two terms, as composite-roughness models have it: a
    facet (Kirchhoff) lobe ``exp(-tan^2 theta / (2 s^2)) / (2 s^2 cos^4 theta)`` from slopes of RMS
    ``s`` (``facet_slope_deg``), which dominates near normal incidence, plus small-scale roughness
    ``mu sin^m g`` with a grazing-angle exponent ``m`` of its own (``grazing_exponent``; Lambert's
    is 2), which dominates towards grazing. ``mu`` is 0.02 of the lobe's peak.
``mixture``
    ``(1 - w) lambert + w rough_interface``, ``w`` = ``mixture_weight``: a bed whose patches
    scatter in both ways.

Every law but ``lambert`` is scaled to ``cos^2 60 deg = 0.25`` at ``theta = 60 deg`` (the middle of a
swath, grazing 30 deg), Lambert's value there, so that switching law changes the shape of the
range dependence, not the overall level of the image.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SCATTERING_LAWS = ("lambert", "lommel_seeliger", "rough_interface", "mixture")
REFERENCE_INCIDENCE_DEG = 60.0
REFERENCE_LEVEL = 0.25
ROUGHNESS_SHARE = 0.02


@dataclass(frozen=True)
class ScatteringLaw:
    """A named law (module docs) and its parameters."""

    name: str = "lambert"
    exponent: float = 2.0
    facet_slope_deg: float = 8.0
    grazing_exponent: float = 1.5
    mixture_weight: float = 0.5

    def __post_init__(self) -> None:
        if self.name not in SCATTERING_LAWS:
            raise ValueError(f"scattering law must be one of {', '.join(SCATTERING_LAWS)}, not {self.name!r}")

    def __call__(self, cos_inc: np.ndarray) -> np.ndarray:
        """Backscatter per unit area at ``cos(theta)`` (0-1)."""
        cos_inc = np.clip(cos_inc, 0.0, 1.0)
        if self.name == "lambert":
            return cos_inc**self.exponent
        if self.name == "mixture":
            rough = ScatteringLaw("rough_interface", facet_slope_deg=self.facet_slope_deg, grazing_exponent=self.grazing_exponent)
            return (1.0 - self.mixture_weight) * cos_inc**self.exponent + self.mixture_weight * rough(cos_inc)
        return self._shape(cos_inc) * (REFERENCE_LEVEL / float(self._shape(np.cos(np.radians(REFERENCE_INCIDENCE_DEG)))))

    def _shape(self, cos_inc: np.ndarray) -> np.ndarray:
        """The unscaled law of ``lommel_seeliger`` and ``rough_interface``."""
        cos_inc = np.asarray(cos_inc, dtype=np.float64)
        if self.name == "lommel_seeliger":
            return cos_inc
        s2 = np.tan(np.radians(self.facet_slope_deg)) ** 2
        c = np.maximum(cos_inc, 1e-6)
        tan2 = (1.0 - c**2) / c**2
        facet = np.exp(-tan2 / (2.0 * s2)) / (2.0 * s2 * c**4)
        # sin(grazing) = cos(incidence)
        roughness = ROUGHNESS_SHARE / (2.0 * s2) * c**self.grazing_exponent
        return np.where(cos_inc > 0, facet + roughness, 0.0)
