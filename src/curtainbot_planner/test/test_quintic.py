"""Quintic segments meet their boundary states and their derivatives are consistent."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from curtainbot_planner.quintic import PiecewiseQuintic, Quintic

finite = st.floats(-5.0, 5.0, allow_nan=False)


@settings(max_examples=40, deadline=None)
@given(st.lists(finite, min_size=6, max_size=6), st.floats(0.1, 10.0))
def test_boundary_states_are_met(values: list[float], duration: float) -> None:
    p0, v0, a0, p1, v1, a1 = (np.array([x]) for x in values)
    q = Quintic.from_boundary(1.0, duration, p0, v0, a0, p1, v1, a1)
    for t, expected in ((1.0, (p0, v0, a0)), (1.0 + duration, (p1, v1, a1))):
        for got, want in zip(q.evaluate(t), expected):
            np.testing.assert_allclose(got, want, atol=1e-9 * max(1.0, duration**2))


@settings(max_examples=20, deadline=None)
@given(st.lists(finite, min_size=6, max_size=6), st.floats(0.5, 5.0), st.floats(0.05, 0.95))
def test_derivatives_match_central_differences(values: list[float], duration: float, fraction: float) -> None:
    q = Quintic.from_boundary(0.0, duration, *(np.array([x]) for x in values))
    t, h = fraction * duration, 1e-5
    p_plus, v_plus, _ = q.evaluate(t + h)
    p_minus, v_minus, _ = q.evaluate(t - h)
    _, v, a = q.evaluate(t)
    np.testing.assert_allclose((p_plus - p_minus) / (2 * h), v, atol=1e-5 * (1 + abs(v[0])))
    np.testing.assert_allclose((v_plus - v_minus) / (2 * h), a, atol=1e-4 * (1 + abs(a[0])))


def test_piecewise_holds_before_and_extrapolates_at_constant_velocity_after() -> None:
    a = Quintic.from_boundary(0.0, 1.0, [0.0], [0.0], [0.0], [0.5], [1.0], [0.0])
    b = Quintic.from_boundary(1.0, 1.0, [0.5], [1.0], [0.0], [1.5], [1.0], [0.0])
    piecewise = PiecewiseQuintic([a, b])
    p, v, acc = piecewise.evaluate(-1.0)
    assert p[0] == 0.0 and v[0] == 0.0
    p, v, acc = piecewise.evaluate(3.0)
    np.testing.assert_allclose([p[0], v[0], acc[0]], [2.5, 1.0, 0.0])
    np.testing.assert_allclose(piecewise.evaluate(1.0)[0], [0.5])


@pytest.mark.parametrize("kind", ["position", "velocity", "acceleration"])
def test_the_c2_checker_catches_a_step(kind: str, c2_series_checker) -> None:
    """The numerical C2 check used on whole plans fails on a step of any derivative."""
    q = Quintic.from_boundary(0.0, 2.0, np.zeros(3), np.zeros(3), np.zeros(3), np.ones(3), np.zeros(3), np.zeros(3))
    t = np.arange(0.0, 2.0, 0.01)
    p, v, a = (np.array(x) for x in zip(*(q.evaluate(x) for x in t)))
    c2_series_checker("smooth", 0.01, np.diff(p, axis=0), v, a)
    step = {"position": 0.001, "velocity": 0.005, "acceleration": 0.2}[kind]
    series = {"position": p, "velocity": v, "acceleration": a}
    series[kind] = series[kind].copy()
    series[kind][100:, 1] += step
    with pytest.raises(AssertionError, match=r"does not integrate|steps"):
        c2_series_checker(
            "stepped", 0.01, np.diff(series["position"], axis=0), series["velocity"], series["acceleration"]
        )
