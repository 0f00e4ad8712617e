"""Feedback and results of the goal kinds without DDS: the measured turn across the yaw's
wrap, the walk's final errors, the installation's release error against the docking
tolerance."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from curtainbot_planner.goal_progress import InstallProgress, TurnProgress, WalkProgress
from curtainbot_planner.planner_config import TurnConfig, WalkConfig


@settings(max_examples=50, deadline=None)
@given(angle=st.floats(-2.5 * math.pi, 2.5 * math.pi), start=st.floats(-math.pi, math.pi), steps=st.integers(20, 80))
def test_the_turned_angle_integrates_the_wrapped_yaw(angle, start, steps) -> None:
    turn = TurnProgress(angle, np.zeros(2), start, TurnConfig())
    for k in range(1, steps + 1):  # each step well below half a turn
        yaw = math.remainder(start + angle * k / steps, 2.0 * math.pi)
        turn.measure(np.array([0.001, 0.0]), yaw)
    assert turn.feedback(1.0, 0.3)["turned_angle"] == pytest.approx(angle, abs=1e-9)
    outcome = turn.result()
    assert outcome.success and outcome.message == ""
    assert outcome.fields == pytest.approx({"heading_error": 0.0, "base_drift": 0.001}, abs=1e-9)


def test_a_turn_that_drifts_fails_with_the_numbers() -> None:
    turn = TurnProgress(0.3, np.zeros(2), 0.0, TurnConfig())
    turn.measure(np.array([0.06, 0.0]), 0.3)
    turn.measure(np.array([0.02, 0.0]), 0.3)
    outcome = turn.result()
    assert not outcome.success and outcome.message == "heading error 0.00 deg, drift 60 mm"


@pytest.mark.parametrize(
    ("xy", "yaw", "success"),
    [((1.5, 0.0), 0.0, True), ((1.549, 0.0), 0.0349, True), ((1.44, 0.0), 0.0, False), ((1.5, 0.0), -0.04, False)],
)
def test_the_walk_is_judged_by_its_position_and_heading_tolerances(xy, yaw, success) -> None:
    walk = WalkProgress(np.array([1.5, 0.0]), 0.0, WalkConfig())
    assert walk.feedback(np.array([0.5, 0.0]), 0.5, 0.3)["distance_remaining"] == pytest.approx(1.0)
    outcome = walk.result(np.array(xy), yaw)
    assert outcome.success is success
    assert outcome.fields["position_error"] == pytest.approx(math.hypot(xy[0] - 1.5, xy[1]))
    assert outcome.fields["heading_error"] == pytest.approx(-yaw)
    assert (outcome.message == "") is success


def test_the_installation_reports_its_phases_and_the_release_error() -> None:
    install = InstallProgress(0.003, 0.0087)
    for phase, errors in [("dock", (0.002, 0.001)), ("transfer", (0.001, 0.001)), ("release", (0.0012, 0.002))]:
        install.feedback(phase, 0.5, errors, 0.3)
        install.feedback(phase, 0.6, errors, 0.3)
    install.feedback("release", 0.7, (math.inf, math.inf), 0.3)  # no measurement: the last one stays
    assert install.phases == ["dock", "transfer", "release"]
    assert install.result().fields == {"final_position_error": 0.0012, "final_orientation_error": 0.002}
    assert install.result().success
    confirmed = install.result((0.0031, 0.001))  # the supervisor's measurement wins
    assert not confirmed.success and confirmed.message.startswith("release error 3.1 mm, 0.06 deg")
    assert not InstallProgress(0.003, 0.0087).result().success  # never released: no error measured
