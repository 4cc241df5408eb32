"""What every sparse-depth source shares: its options base, and soundings helpers."""

from __future__ import annotations

from abc import abstractmethod

import numpy as np

from sssbathy.options import StageOptions
from sssbathy.products import Soundings
from sssbathy.stages.base import SparseSource
from sssbathy.swath import Swath

class SparseOptions(StageOptions):
    """Options every sparse-depth source has (none yet; ``sparse.degraded`` thins and perturbs any source)."""


class SparseSourceBase(SparseSource):
    """A source whose soundings are what :meth:`measure` finds on each line."""

    options: SparseOptions

    def soundings(self, swath: Swath) -> Soundings:
        return self.measure(swath)

    @abstractmethod
    def measure(self, swath: Swath) -> Soundings:
        """The source's soundings of ``swath``."""


def empty_soundings(swath: Swath, source: str) -> Soundings:
    """No soundings for a line (nadir depth all NaN)."""
    empty = np.zeros(0)
    return Soundings(empty, empty.copy(), empty.copy(), empty.copy(), np.zeros(0, dtype=np.int64), source,
                     np.full(swath.n_pings, np.nan))


def nadir_soundings(swath: Swath, altitude: np.ndarray, sigma: np.ndarray, source: str) -> Soundings:
    """One sounding per ping with a finite altitude, under the sensor (depth = sensor depth + altitude)."""
    depth = swath.sensor_depth_m + altitude
    good = np.isfinite(depth) & np.isfinite(sigma)
    ping = np.flatnonzero(good)
    return Soundings(swath.x[ping], swath.y[ping], depth[ping], np.asarray(sigma, dtype=np.float64)[ping], ping, source,
                     np.where(good, depth, np.nan))
