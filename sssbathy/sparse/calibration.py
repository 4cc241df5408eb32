"""Calibrating the bottom tracker's first-echo angle on lines that also have an altimeter.

A sidescan whose vertical beam does not reach nadir sees its first seabed echo where the
inner edge of the beam meets the seabed, at ``altitude / sin(edge)``, so ``sparse.nadir`` needs
that angle (``beam_edge_depression_deg``). It is a property of the sonar model and its mounting,
not of the survey: measure it once on lines where a recorded altitude exists, then track the
bottom on lines (or whole surveys) that have none. The sidescan alone does not fix it (see
docs/sparse.md), which is why this is a separate, explicit step.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sssbathy.errors import DataFileError
from sssbathy.sparse.bottom_track import TrackerSettings, track_bottom
from sssbathy.swath import Swath

MIN_PINGS = 10


@dataclass
class LineCalibration:
    """One line's evidence: pings with both a track and a recorded altitude, and its own angle."""

    source: str
    pings: int
    edge_deg: float
    ratio_iqr: tuple[float, float]


@dataclass
class EdgeCalibration:
    """The calibrated angle over all lines, with the per-line values it came from."""

    edge_deg: float
    pings: int
    lines: list[LineCalibration] = field(default_factory=list)

    @property
    def spread_deg(self) -> float:
        """Largest minus smallest per-line angle (0 for one line): how much the lines agree."""
        angles = [line.edge_deg for line in self.lines]
        return float(max(angles) - min(angles)) if angles else 0.0


def edge_from_ratio(ratio: float) -> float:
    """The first-echo angle (deg) whose sine is recorded altitude / straight-down track (capped at 90)."""
    return float(np.degrees(np.arcsin(min(max(ratio, 0.0), 1.0))))


def calibrate_beam_edge(swaths: list[Swath], settings: TrackerSettings | None = None) -> EdgeCalibration:
    """Estimate ``beam_edge_depression_deg`` from lines with a recorded altitude.

    Each line is tracked with the straight-down geometry; ``sin(edge)`` is the median over all
    pings of recorded altitude / tracked first-return altitude (a median, so dropouts and the
    altimeter's held readings do not pull it). Raises :class:`DataFileError` naming the file for a
    line with fewer than ``MIN_PINGS`` pings that have both.
    """
    ratios: list[np.ndarray] = []
    lines: list[LineCalibration] = []
    for swath in swaths:
        track = track_bottom(swath, settings)
        both = np.isfinite(track.altitude_m) & np.isfinite(swath.altitude_m) & (track.altitude_m > 0)
        if both.sum() < MIN_PINGS:
            raise DataFileError(f"{swath.source}: only {int(both.sum())} pings have both a recorded altitude and a bottom track "
                                f"(need {MIN_PINGS}); calibrate on lines recorded with an altimeter")
        ratio = swath.altitude_m[both] / track.altitude_m[both]
        ratios.append(ratio)
        q1, q3 = np.percentile(ratio, [25, 75])
        lines.append(LineCalibration(str(swath.source), int(both.sum()), edge_from_ratio(float(np.median(ratio))), (edge_from_ratio(q1), edge_from_ratio(q3))))
    everything = np.concatenate(ratios)
    return EdgeCalibration(edge_from_ratio(float(np.median(everything))), int(everything.size), lines)
