"""Swing trajectories: at rest at both ends, apex at the step height, consistent derivatives."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from curtainbot_planner.swing_trajectory import SwingTrajectory

coordinate = st.floats(-0.4, 0.4, allow_nan=False)


@settings(max_examples=30, deadline=None)
@given(
    st.tuples(coordinate, coordinate, st.floats(0.0, 0.1)),
    st.tuples(coordinate, coordinate, st.floats(0.0, 0.1)),
    st.floats(0.03, 0.2),
    st.floats(0.5, 3.0),
)
def test_swing_is_at_rest_at_its_ends_and_clears_the_step_height(lift, touch, height, duration) -> None:
    swing = SwingTrajectory(0, 1.0, 1.0 + duration, np.array(lift), np.array(touch), height)
    for t, end in ((1.0, lift), (1.0 + duration, touch)):
        p, v, a = swing.evaluate(t)
        np.testing.assert_allclose(p, end, atol=1e-12)
        np.testing.assert_allclose(v, 0.0, atol=1e-9)
        np.testing.assert_allclose(a, 0.0, atol=1e-8)
    times = np.linspace(1.0, 1.0 + duration, 401)
    z = np.array([swing.evaluate(t)[0][2] for t in times])
    assert z.max() >= max(lift[2], touch[2]) + height - 1e-9
    assert z.min() >= min(lift[2], touch[2]) - 1e-12  # never below the lower end: no scuffing
    h = 1e-6
    for t in times[1:-1:40]:
        p_plus, v_plus, _ = swing.evaluate(t + h)
        p_minus, v_minus, _ = swing.evaluate(t - h)
        _, v, a = swing.evaluate(t)
        np.testing.assert_allclose((p_plus - p_minus) / (2 * h), v, atol=1e-5)
        np.testing.assert_allclose((v_plus - v_minus) / (2 * h), a, atol=1e-3)
