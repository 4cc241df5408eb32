"""Survey line layout: lines end at the area's margin whatever their direction."""

from __future__ import annotations

import numpy as np
import pytest

from sssbathy.sim.survey import lawnmower_waypoints


@pytest.mark.parametrize("direction", [0.0, 90.0, 45.0, 135.0, 30.0])
def test_lines_stay_inside_the_margin_and_reach_it(direction: float) -> None:
    bounds, margin = (0.0, 0.0, 200.0, 200.0), 10.0
    lines = lawnmower_waypoints(bounds, direction, 25.0, 4, margin)
    assert len(lines) == 4
    for start, end in lines:
        for point in (start, end):
            assert np.all(point >= margin - 1e-9) and np.all(point <= 200.0 - margin + 1e-9)
            # Each end lies on the margin box's edge (the line is the whole chord, not a shorter piece).
            assert min(abs(point - margin).min(), abs(point - (200.0 - margin)).min()) < 1e-9
        heading = np.degrees(np.arctan2(*(end - start))) % 180.0
        assert heading == pytest.approx(direction % 180.0, abs=1e-6)


def test_axis_aligned_lines_span_the_area() -> None:
    (start, end), *_ = lawnmower_waypoints((0.0, 0.0, 200.0, 100.0), 0.0, 20.0, 3, 5.0)
    assert start == pytest.approx([80.0, 5.0]) and end == pytest.approx([80.0, 95.0])
