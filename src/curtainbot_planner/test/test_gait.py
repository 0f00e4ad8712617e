"""Gait schedules: stance counts, swing timing, and the duty-factor floor that keeps three feet down."""

from __future__ import annotations

import numpy as np
import pytest

from curtainbot_planner.exceptions import PlannerConfigError
from curtainbot_planner.gait import Gait, minimum_duty_factor
from curtainbot_planner.planner_config import GaitConfig


def stance_counts(gait: Gait, samples: int = 2000) -> np.ndarray:
    times = np.linspace(0.0, 2.0 * gait.cycle_time, samples, endpoint=False)
    return np.array([sum(gait.in_stance(leg, t) for leg in range(6)) for t in times])


@pytest.mark.parametrize(
    ("pattern", "duty", "most_swinging"), [("tripod", 0.5, 3), ("ripple", 2 / 3, 2), ("wave", 5 / 6, 1)]
)
def test_patterns_swing_as_many_legs_as_their_duty_factor_allows(pattern: str, duty: float, most_swinging: int) -> None:
    gait = Gait(GaitConfig(pattern=pattern, duty_factor=duty, cycle_time=3.0))
    counts = stance_counts(gait)
    assert counts.min() == 6 - most_swinging
    assert gait.min_stance_count() == 6 - most_swinging
    # each leg is in stance for its duty factor of the time
    times = np.linspace(0.0, 3.0, 3000, endpoint=False)
    for leg in range(6):
        assert np.mean([gait.in_stance(leg, t) for t in times]) == pytest.approx(duty, abs=2e-3)


def test_tripod_groups_alternate() -> None:
    gait = Gait(GaitConfig(pattern="tripod", duty_factor=0.5, cycle_time=4.0))
    first = {leg for leg in range(6) if not gait.in_stance(leg, 0.5)}
    second = {leg for leg in range(6) if not gait.in_stance(leg, 2.5)}
    assert first == {0, 2, 4} and second == {1, 3, 5}


@pytest.mark.parametrize("pattern", ["tripod", "ripple", "wave"])
def test_a_duty_factor_below_the_floor_is_refused_with_the_floor(pattern: str) -> None:
    floor = minimum_duty_factor(pattern)
    Gait(GaitConfig(pattern=pattern, duty_factor=floor + 1e-6))
    with pytest.raises(PlannerConfigError, match="minimum duty factor"):
        Gait(GaitConfig(pattern=pattern, duty_factor=floor - 0.02))


def test_swing_intervals_cover_the_window() -> None:
    gait = Gait(GaitConfig(pattern="wave", duty_factor=5 / 6, cycle_time=6.0), t_start=1.0)
    intervals = gait.swing_intervals(0, 1.0, 13.0)
    assert [round(i.t_lift, 9) for i in intervals] == [3.0, 9.0]  # leg1 lifts at 2/6 of the cycle
    for interval in intervals:
        assert interval.t_touch - interval.t_lift == pytest.approx(1.0)
        assert not gait.in_stance(0, interval.t_lift + 0.5)
        assert gait.in_stance(0, interval.t_touch + 1e-6)


def test_unknown_pattern_lists_the_choices() -> None:
    with pytest.raises(PlannerConfigError, match="tripod"):
        Gait(GaitConfig(pattern="gallop"))
