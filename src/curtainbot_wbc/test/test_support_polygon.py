"""Support margin against analytic geometry (a unit square)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from curtainbot_wbc.support_polygon import convex_hull, support_margin

SQUARE = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0), (0.5, 0.5)]


def test_hull_drops_interior_points_and_is_counter_clockwise() -> None:
    hull = convex_hull(SQUARE)
    assert len(hull) == 4
    area = 0.5 * sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(hull, hull[1:] + hull[:1]))
    assert area == pytest.approx(1.0)


@given(x=st.floats(-2.0, 3.0), y=st.floats(-2.0, 3.0))
def test_margin_is_the_signed_distance_to_the_square(x: float, y: float) -> None:
    if 0.0 <= x <= 1.0 and 0.0 <= y <= 1.0:
        expected = min(x, 1.0 - x, y, 1.0 - y)
    else:
        expected = -math.hypot(max(0.0, -x, x - 1.0), max(0.0, -y, y - 1.0))
    assert support_margin((x, y), SQUARE) == pytest.approx(expected, abs=1e-12)


def test_fewer_than_three_feet_have_no_polygon() -> None:
    assert support_margin((0.0, 0.0), [(0.0, 0.0), (1.0, 0.0)]) == -math.inf
