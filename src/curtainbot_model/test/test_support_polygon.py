"""Support margin against analytic geometry (a unit square, an equilateral tripod) and
containment (hypothesis over random point sets)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from curtainbot_model.support_polygon import convex_hull, support_margin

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


def test_equilateral_tripod_margin_is_its_inradius() -> None:
    radius = 1.58
    feet = [(radius * math.cos(a), radius * math.sin(a)) for a in np.radians([-30.0, 90.0, 210.0])]
    assert support_margin((0.0, 0.0), feet) == pytest.approx(radius / 2.0)


@settings(max_examples=50, deadline=None)
@given(
    st.lists(st.tuples(st.floats(-2, 2), st.floats(-2, 2)), min_size=3, max_size=6), st.floats(-2, 2), st.floats(-2, 2)
)
def test_margin_sign_matches_containment(points, x: float, y: float) -> None:
    hull = np.array(convex_hull(points))
    if len(hull) < 3 or abs(_cross(hull[1] - hull[0], hull[2] - hull[0])) < 1e-3:
        return
    inside = all(_cross(b - a, np.array([x, y]) - a) >= 0 for a, b in zip(hull, np.roll(hull, -1, axis=0)))
    margin = support_margin((x, y), points)
    assert (margin >= -1e-12) == inside or abs(margin) < 1e-9


def _cross(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), count=st.integers(3, 12), repeats=st.integers(0, 3))
def test_hull_vertices_are_qhulls(seed: int, count: int, repeats: int) -> None:
    """Random points (some repeated) against scipy's Qhull: the same vertices, counter-clockwise."""
    from scipy.spatial import ConvexHull

    rng = np.random.default_rng(seed)
    points = rng.uniform(-2.0, 2.0, (count, 2))
    points = np.vstack((points, points[rng.integers(0, count, repeats)]))
    hull = convex_hull(points)
    reference = ConvexHull(points)
    assert sorted(hull) == sorted(map(tuple, points[reference.vertices].tolist()))
    area = 0.5 * sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(hull, hull[1:] + hull[:1]))
    assert area == pytest.approx(reference.volume, rel=1e-12)


def test_feet_as_an_array_of_3d_points_are_their_x_y() -> None:
    """An n x 3 array (the WBC's stance feet) gives the margin of its rows' x, y."""
    rng = np.random.default_rng(2)
    feet = rng.uniform(-1.0, 1.0, size=(6, 3))
    point = rng.uniform(-0.5, 0.5, size=3)
    expected = support_margin(point, [(x, y) for x, y, _ in feet.tolist()])
    assert support_margin(point, feet) == expected
    assert support_margin(point, np.asfortranarray(feet)) == expected
