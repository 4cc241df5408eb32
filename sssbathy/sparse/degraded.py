"""``sparse.degraded``: another source's soundings on only part of the lines, or with noise and bias.

The ablations' stage: how the map degrades with less sparse depth (the paper's 100 / 50 / 30 %
rows) or with worse sparse depth. It wraps one of the built-in sources, named by ``source`` with
its own options in ``source_options``::

    sparse_depth:
      type: sparse.degraded
      options: {source: sparse.altimeter, fraction: 0.3, seed: 1}

The lines that keep their soundings are ``round(fraction * n)`` of the survey's ``n`` input files,
chosen by a hash of the seed and each file's name: the same files for the same seed, whatever
their order, and the sets nested (the 30 % within the 50 % within 100 %).
"""

from __future__ import annotations

import hashlib
import logging
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import ValidationError, model_validator

from sssbathy.options import StageOptions, option
from sssbathy.products import Soundings
from sssbathy.sparse.altimeter import AltimeterSource
from sssbathy.sparse.base import SparseSourceBase, empty_soundings
from sssbathy.sparse.dvl import DvlSource
from sssbathy.sparse.nadir import NadirOptions, NadirSource
from sssbathy.stages.base import RunContext, SparseSource
from sssbathy.swath import Swath

log = logging.getLogger(__name__)

SOURCES: dict[str, type[SparseSourceBase]] = {cls.name: cls for cls in (AltimeterSource, NadirSource, DvlSource)}
"""The sources ``sparse.degraded`` can wrap."""


class DegradedOptions(StageOptions):
    source: Literal["sparse.altimeter", "sparse.nadir", "sparse.dvl"] = option(
        "sparse.altimeter", description="the source whose soundings are degraded")
    source_options: dict[str, Any] = option(
        default={}, description="that source's options, as its own stage entry takes them")
    fraction: float = option(1.0, description="share of the survey's lines that keep their soundings", ge=0, le=1)
    left_out: Literal["none", "bottom-track"] = option(
        "none", description="what the other lines get: no soundings, or their nadir depth from sparse.nadir's default "
        "path tracker (a survey whose altimeter worked on some lines only)")
    noise_m: float = option(0.0, description="Gaussian noise added to every kept sounding (sigma grows with it)", unit="m", ge=0)
    bias_m: float = option(0.0, description="constant offset added to every kept sounding's depth", unit="m")
    seed: int = option(0, description="seed of the line choice and of the noise")

    @model_validator(mode="after")
    def _source_options_fit(self) -> DegradedOptions:
        try:
            SOURCES[self.source].Options.model_validate(self.source_options)
        except ValidationError as error:  # one line per problem, each naming the source's option
            raise ValueError("; ".join(f"{self.source} option {'.'.join(str(p) for p in e['loc'])}: {e['msg']}"
                                       for e in error.errors())) from None
        return self


class DegradedSource(SparseSource):
    """The soundings of ``source`` on ``fraction`` of the lines, with ``noise_m`` and ``bias_m`` added."""

    name = "sparse.degraded"
    Options = DegradedOptions
    options: DegradedOptions

    def __init__(self, options: DegradedOptions, context: RunContext) -> None:
        super().__init__(options, context)
        cls = SOURCES[options.source]
        self.inner = cls(cls.Options.model_validate(options.source_options), context)
        self._kept: set[Path] | None = None

    def select_lines(self, paths: list[Path]) -> list[Path]:
        """Choose the lines that keep their soundings (see the module docstring)."""
        keyed = sorted(paths, key=lambda p: hashlib.sha256(f"{self.options.seed}:{Path(p).name}".encode()).hexdigest())
        count = int(round(self.options.fraction * len(paths)))
        self._kept = {Path(p) for p in keyed[:count]}
        log.info("%s: %d of %d lines keep their %s soundings", self.name, count, len(paths), self.options.source)
        return [p for p in paths if Path(p) in self._kept]

    def soundings(self, swath: Swath) -> Soundings:
        if self._kept is not None and Path(swath.source) not in self._kept:
            if self.options.left_out == "none":
                return empty_soundings(swath, self.inner.name)
            tracked = NadirSource(NadirOptions(), self.context).measure(swath)
            log.info("%s: %s: left out; nadir depth from the bottom track in %d of %d pings",
                     self.name, swath.source, tracked.count, swath.n_pings)
            return tracked
        soundings = self.inner.soundings(swath)
        if self.options.noise_m > 0 or self.options.bias_m != 0:
            digest = hashlib.sha256(f"{self.options.seed}:{Path(swath.source).name}".encode()).digest()
            rng = np.random.default_rng(int.from_bytes(digest[:8], "little"))
            shift = self.options.bias_m + rng.normal(0.0, self.options.noise_m, soundings.count) if self.options.noise_m > 0 \
                else self.options.bias_m
            soundings.depth_m = soundings.depth_m + shift
            soundings.nadir_depth_m = soundings.nadir_depth_m + self.options.bias_m
            soundings.sigma_m = np.hypot(soundings.sigma_m, self.options.noise_m)
        return soundings
