"""Scenario metrics on synthetic recordings with a known answer (no ROS)."""

from __future__ import annotations

import math
from types import SimpleNamespace as Ns

import numpy as np
import pytest

from curtainbot_bringup.scenario_metrics import Metric, _panel_motion_after, max_stance_slip

RADIUS = 0.08


class Topic:
    def __init__(self, times, messages) -> None:
        self.times, self.messages = np.asarray(times, dtype=float), messages

    def stamp(self) -> np.ndarray:
        return self.times

    def field(self, path: str) -> np.ndarray:
        values = []
        for message in self.messages:
            for part in path.split("."):
                message = getattr(message, part)
            values.append(message)
        return np.asarray(values, dtype=float)


def _bag(foot_path, contact) -> dict:
    """One foot (leg 1) following `foot_path(t) -> (centre, roll angle about x)`, the others still."""
    times = np.arange(0.0, 2.0, 0.01)
    feet, targets = [], []
    for t in times:
        poses = []
        for leg in range(6):
            centre, angle = foot_path(t) if leg == 0 else (np.array([leg, 0.0, RADIUS]), 0.0)
            orientation = Ns(w=math.cos(angle / 2), x=math.sin(angle / 2), y=0.0, z=0.0)
            poses.append(Ns(position=Ns(x=centre[0], y=centre[1], z=centre[2]), orientation=orientation))
        feet.append(Ns(poses=poses))
        targets.append(Ns(feet=[Ns(in_contact=contact(t) if leg == 0 else True) for leg in range(6)]))
    return {"/sim/foot_positions": Topic(times, feet), "/swing_foot_targets": Topic(times, targets)}


def test_a_rolling_foot_does_not_slip_a_sliding_one_does() -> None:
    # Rolling about x by 0.2 rad: the centre travels r * angle along -y, the contact point stays.
    rolling = _bag(lambda t: (np.array([0.0, -RADIUS * 0.1 * t, RADIUS]), 0.1 * t), lambda t: True)
    assert max_stance_slip(rolling, RADIUS) < 1e-4
    sliding = _bag(lambda t: (np.array([0.02 * t, 0.0, RADIUS]), 0.0), lambda t: True)
    assert max_stance_slip(sliding, RADIUS) == pytest.approx(0.02 * (1.99 - 0.2), abs=1e-9)


def test_swing_motion_and_settling_are_not_slip() -> None:
    # Moves 0.3 m while swinging (t < 1 s), then stands still: no slip.
    swing = _bag(lambda t: (np.array([0.3 * min(t, 1.0), 0.0, RADIUS]), 0.0), lambda t: t >= 1.0)
    assert max_stance_slip(swing, RADIUS) == pytest.approx(0.0, abs=1e-12)


def test_metric_bounds() -> None:
    assert Metric("max_base_drift", 0.04, "m", 0.05).passed and not Metric("max_base_drift", 0.06, "m", 0.05).passed
    assert Metric("min_stability_margin", 0.1, "m", 0.0).passed and not Metric("min_walk", 0.04, "m/s", 0.05).passed
    assert not Metric("final_docking_error", math.nan, "m", 0.003).passed
    assert Metric("x", math.nan, "m", 1.0).as_dict()["value"] is None


def test_a_panel_that_leaves_its_mark_after_the_release_is_measured() -> None:
    times = np.arange(0.0, 4.0, 0.01)

    def panel(z_of_t) -> dict:
        poses = [Ns(pose=Ns(position=Ns(x=1.2, y=0.0, z=z_of_t(t)))) for t in times]
        return {"/sim/panel_pose": Topic(times, poses)}

    stays = panel(lambda t: 3.4 - 0.3 * max(0.0, 1.0 - t))  # lifted onto its mark by 1 s, then still
    assert _panel_motion_after(stays, 2.0) == pytest.approx(0.0, abs=1e-12)
    falls = panel(lambda t: 3.4 - 0.155 * min(1.0, max(0.0, t - 3.0)))  # comes down 155 mm at 3 s
    assert _panel_motion_after(falls, 2.0) == pytest.approx(0.155 * 0.99, abs=1e-9)
    assert math.isnan(_panel_motion_after({}, 2.0))  # not recorded: the metric fails (NaN)
