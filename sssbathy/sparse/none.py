"""``sparse.none``: no sparse depth at all (the sidescan-only ablation)."""

from __future__ import annotations

from sssbathy.products import Soundings
from sssbathy.sparse.base import SparseOptions, SparseSourceBase, empty_soundings
from sssbathy.swath import Swath


class NoSparseSource(SparseSourceBase):
    """Produce no soundings, so the estimator sees an empty sparse-depth image."""

    name = "sparse.none"
    Options = SparseOptions

    def measure(self, swath: Swath) -> Soundings:
        return empty_soundings(swath, self.name)
