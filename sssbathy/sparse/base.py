"""Options and behaviour shared by every sparse-depth source: line fraction, noise and bias injection."""

from __future__ import annotations

import hashlib
import logging
from abc import abstractmethod
from pathlib import Path

import numpy as np

from sssbathy.options import StageOptions, option
from sssbathy.products import Soundings
from sssbathy.stages.base import RunContext, SparseSource
from sssbathy.swath import Swath

log = logging.getLogger(__name__)


class SparseOptions(StageOptions):
    """Options every sparse-depth source has."""

    fraction: float = option(
        1.0, description="share of the survey lines that contribute soundings (chosen reproducibly from seed)", ge=0, le=1
    )
    noise_m: float = option(0.0, description="Gaussian noise added to every sounding (robustness studies)", unit="m", ge=0)
    bias_m: float = option(0.0, description="constant offset added to every sounding depth (robustness studies)", unit="m")
    seed: int = option(0, description="seed of the line choice and of the injected noise")


class SparseSourceBase(SparseSource):
    """Implements ``fraction``, ``noise_m`` and ``bias_m`` on top of a source's own :meth:`measure`."""

    options: SparseOptions

    def __init__(self, options: SparseOptions, context: RunContext) -> None:
        super().__init__(options, context)
        self._selected: set[Path] | None = None

    def select_lines(self, paths: list[Path]) -> list[Path]:
        """Choose ``round(fraction * n)`` of the lines, the same ones for the same seed and file names."""
        keyed = sorted(paths, key=lambda p: hashlib.sha256(f"{self.options.seed}:{Path(p).name}".encode()).hexdigest())
        count = int(round(self.options.fraction * len(paths)))
        self._selected = {Path(p) for p in keyed[:count]}
        log.info("%s: %d of %d lines contribute soundings", self.name, count, len(paths))
        return [p for p in paths if Path(p) in self._selected]

    def soundings(self, swath: Swath) -> Soundings:
        if self._selected is not None and Path(swath.source) not in self._selected:
            return empty_soundings(swath, self.name)
        soundings = self.measure(swath)
        if self.options.noise_m > 0 or self.options.bias_m != 0:
            digest = hashlib.sha256(f"{self.options.seed}:{Path(swath.source).name}".encode()).digest()
            rng = np.random.default_rng(int.from_bytes(digest[:8], "little"))
            shift = self.options.bias_m + rng.normal(0.0, self.options.noise_m, soundings.count) if self.options.noise_m > 0 else self.options.bias_m
            soundings.depth_m = soundings.depth_m + shift
            soundings.nadir_depth_m = soundings.nadir_depth_m + self.options.bias_m
            soundings.sigma_m = np.hypot(soundings.sigma_m, self.options.noise_m)
        return soundings

    @abstractmethod
    def measure(self, swath: Swath) -> Soundings:
        """The source's soundings of ``swath`` before any injected noise."""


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
