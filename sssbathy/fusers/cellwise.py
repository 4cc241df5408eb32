"""``fusers.weighted``, ``fusers.mean`` and ``fusers.threshold``: per-cell means of placed points.

All three keep per-cell sums only (see :mod:`sssbathy.fusers.accumulator`), so memory grows with
the grid, not with the number of points. The confidence band is, as in the paper, the mean of
the weights 1/sigma^2 of the estimates in a cell, whichever mean the depth uses.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sssbathy.errors import ConfigError
from sssbathy.fusers.accumulator import CellAccumulator
from sssbathy.options import StageOptions, option
from sssbathy.products import FusedGrid, PlacedPoints
from sssbathy.stages.base import Fuser, GridSpec, RunContext

MIN_SIGMA_M = 1e-3  # floor so that one over-confident estimate cannot own a cell


class WeightedOptions(StageOptions):
    max_sigma_m: float | None = option(
        None, description="drop estimates whose sigma exceeds this before fusing (none: keep all)", unit="m", gt=0
    )


class ThresholdOptions(StageOptions):
    max_sigma_m: float = option(
        1.0, description="drop estimates whose sigma exceeds this, then fuse by 1/sigma^2 weights", unit="m", gt=0
    )


class MeanOptions(StageOptions):
    pass


class _CellFuser(Fuser):
    """Shared machinery: the accumulator, the sigma cut, and the grid at the end."""

    weighted = True

    def __init__(self, options: StageOptions, context: RunContext, grid: GridSpec) -> None:
        super().__init__(options, context, grid)
        self.accumulator = CellAccumulator(grid.resolution_m)
        self.dropped = 0

    def _max_sigma(self) -> float | None:
        return getattr(self.options, "max_sigma_m", None)

    def add(self, points: PlacedPoints) -> None:
        sigma = np.maximum(points.sigma_m, MIN_SIGMA_M)
        keep = np.isfinite(points.depth_m) & np.isfinite(sigma)
        limit = self._max_sigma()
        if limit is not None:
            keep &= sigma <= limit
        self.dropped += int(points.count - keep.sum())
        inv_var = 1.0 / sigma[keep] ** 2
        weight = inv_var if self.weighted else np.ones_like(inv_var)  # the same array: summed once
        self.accumulator.add(points.x[keep], points.y[keep], points.depth_m[keep], weight, inv_var)

    def merge(self, other: Fuser) -> None:
        if not isinstance(other, _CellFuser):
            raise TypeError(f"cannot merge a {type(other).__name__} into a {type(self).__name__}")
        self.accumulator.merge(other.accumulator)
        self.dropped += other.dropped

    def keep_on_disk(self, folder: Path) -> None:
        self.accumulator.keep_on_disk(folder)

    def state(self) -> dict[str, np.ndarray]:
        state = self.accumulator.to_arrays()
        state["dropped"] = np.array(self.dropped)
        return state

    def load_state(self, state: dict[str, np.ndarray]) -> None:
        self.accumulator = CellAccumulator.from_arrays(state)
        self.dropped = int(state["dropped"])

    def result(self) -> FusedGrid | None:
        if self.context.crs is None:
            raise ConfigError("the output CRS was never resolved")
        return self.accumulator.grid(self.context.crs, self.grid.aoi, self.grid.max_cells)


class WeightedFuser(_CellFuser):
    """Confidence-weighted mean per cell (weight 1/sigma^2), optionally after a sigma cut."""

    name = "fusers.weighted"
    Options = WeightedOptions


class ThresholdFuser(_CellFuser):
    """Drop estimates with sigma above ``max_sigma_m``, then the confidence-weighted mean."""

    name = "fusers.threshold"
    Options = ThresholdOptions


class MeanFuser(_CellFuser):
    """Plain (unweighted) mean of all estimates in each cell."""

    name = "fusers.mean"
    Options = MeanOptions
    weighted = False
