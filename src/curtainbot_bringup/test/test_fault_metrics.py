"""Fault-run metrics on synthetic recordings with a known answer (no ROS)."""

from __future__ import annotations

import math
from types import SimpleNamespace as Ns

import numpy as np
import pytest

from curtainbot_bringup import fault_metrics as fm
from curtainbot_bringup import scenario_metrics
from curtainbot_bringup.fault_injection import Fault
from curtainbot_bringup.operator import Outcome

T0, T1 = 2.0, 4.0  # the fault and the end of its window [s]
TIMES = np.arange(0.0, 5.0, 0.01)
RADIUS = 0.08


class Recorded:
    """A recorded topic as the bag reader gives it: stamps, messages, dotted fields."""

    def __init__(self, times, messages) -> None:
        self.times, self.messages = np.asarray(times, dtype=float), list(messages)

    def stamp(self) -> np.ndarray:
        return self.times

    def field(self, path: str) -> np.ndarray:
        def resolve(message):
            for part in path.split("."):
                message = getattr(message, part)
            return message

        return np.array([resolve(m) for m in self.messages])


def point(x, y, z):
    return Ns(x=x, y=y, z=z)


def pose(p, angle: float = 0.0):
    return Ns(position=point(*p), orientation=Ns(w=math.cos(angle / 2), x=math.sin(angle / 2), y=0.0, z=0.0))


def poses(path) -> Recorded:
    return Recorded(TIMES, [Ns(pose=pose(path(t))) for t in TIMES])


def test_the_panel_dropping_after_the_fault_is_measured_from_its_height_then() -> None:
    ee = lambda t: (1.0, 0.0, 1.6 - 0.1 * t)  # noqa: E731 (the arm lowers all along)
    held = {fm.PANEL: poses(lambda t: (1.05, 0.0, 1.6 - 0.1 * t)), fm.EE: poses(ee)}
    assert fm.max_panel_drop(held, T0, T1) == pytest.approx(0.1 * (T1 - T0), abs=1e-9)  # lowered with the arm
    assert fm.max_panel_offset_from_ee(held, T0, T1) == pytest.approx(0.0, abs=1e-12)  # it moved with the cup
    falling = {
        fm.PANEL: poses(lambda t: (1.05, 0.0, 1.6 - 0.1 * t - (0.5 * 9.81 * (t - 2.5) ** 2 if t > 2.5 else 0.0))),
        fm.EE: poses(ee),
    }
    fall = 0.5 * 9.81 * (T1 - 2.5) ** 2
    assert fm.max_panel_offset_from_ee(falling, T0, T1) == pytest.approx(fall, rel=1e-9)
    # A drop before the fault is not the fault's: the window starts at the panel's height then.
    early = {fm.PANEL: poses(lambda t: (1.05, 0.0, 1.0 if t >= 1.0 else 1.6))}
    assert fm.max_panel_drop(early, T0, T1) == 0.0


def test_base_motion_is_the_largest_distance_from_the_pose_at_the_fault() -> None:
    base = Recorded(TIMES, [Ns(pose=Ns(pose=pose((0.3 * t, 0.0, 1.0 + (0.004 if t > 3 else 0.0))))) for t in TIMES])
    # 0.3 m/s to the end of the window, 4 mm up.
    assert fm.max_base_motion({fm.BASE: base}, T0, T1) == pytest.approx(math.hypot(0.3 * (T1 - T0), 0.004), rel=1e-9)


def feet_bag(leg1_path, leg1_in_contact: bool) -> dict:
    feet, targets = [], []
    for t in TIMES:
        feet.append(Ns(poses=[pose(*leg1_path(t)) if leg == 0 else pose((leg, 0.0, RADIUS)) for leg in range(6)]))
        targets.append(Ns(feet=[Ns(in_contact=leg1_in_contact if leg == 0 else True) for leg in range(6)]))
    return {fm.FEET: Recorded(TIMES, feet), fm.FOOT_TARGETS: Recorded(TIMES, targets)}


def test_a_stance_foot_sliding_counts_a_rolling_one_and_a_swing_foot_do_not() -> None:
    sliding = feet_bag(lambda t: ((0.01 * max(t - T0, 0.0), 0.0, RADIUS), 0.0), True)
    assert fm.max_stance_foot_slide(sliding, T0, T1, RADIUS) == pytest.approx(0.01 * (T1 - T0), abs=1e-9)
    # Rolling about x: the centre moves r * angle along -y; the point that touched rises on a
    # cycloid, horizontally only r (angle - sin angle) = 0.08 * (0.2 - sin 0.2) = 0.107 mm.
    rolling = feet_bag(lambda t: ((0.0, -RADIUS * 0.1 * t, RADIUS), 0.1 * t), True)
    assert fm.max_stance_foot_slide(rolling, T0, T1, RADIUS) == pytest.approx(RADIUS * (0.2 - math.sin(0.2)), rel=1e-6)
    swinging = feet_bag(lambda t: ((0.2 * t, 0.0, RADIUS + 0.1), 0.0), False)  # in the air at the fault
    assert fm.max_stance_foot_slide(swinging, T0, T1, RADIUS) == pytest.approx(0.0, abs=1e-12)


def driver(active_at, faults_at=None) -> dict:
    faults_at = faults_at or (lambda t: [])
    return {fm.DRIVER_STATUS: Recorded(TIMES, [Ns(active=active_at(t), faults=faults_at(t)) for t in TIMES])}


def test_the_driver_stopping_and_coming_back_by_itself() -> None:
    stays = driver(lambda t: t < T0 + 0.03)  # HOLD 30 ms after the fault
    assert fm.driver_reactivations(stays, T0, T1) == 0.0
    assert fm.driver_active_time(stays, T0, T1) == 0.0  # within FAULT_REACTION
    resumes = driver(lambda t: t < T0 + 0.03 or t >= 3.0)  # active again after 1 s
    assert fm.driver_reactivations(resumes, T0, T1) == 1.0
    assert fm.driver_active_time(resumes, T0, T1) == pytest.approx(T1 - 3.0, abs=0.011)
    assert math.isnan(fm.driver_reactivations({}, T0, T1)) and math.isnan(fm.driver_active_time({}, T0, T1))


def test_the_vacuum_fault_latency_from_the_leak() -> None:
    lost = Ns(kind=fm.KIND_VACUUM_LOST)
    other = Ns(kind=fm.KIND_VACUUM_LOST - 1)
    bag = driver(lambda t: False, lambda t: [other] + ([lost] if t >= T0 + 0.12 else []))
    assert fm.vacuum_fault_latency(bag, T0) == pytest.approx(0.12, abs=0.011)
    assert math.isnan(fm.vacuum_fault_latency(driver(lambda t: False, lambda t: [other]), T0))
    assert math.isnan(fm.vacuum_fault_latency({}, T0))


def test_a_fault_run_is_judged_on_its_window_and_what_applies_to_its_fault(monkeypatch) -> None:
    monkeypatch.setattr(scenario_metrics, "common_metrics", lambda *a: [])
    robot = Ns(legs=[Ns(foot_radius=RADIUS)])
    scenario = Ns(bounds={"max_driver_active_after_fault": 0.0})
    bag = {**driver(lambda t: t < T0), **feet_bag(lambda t: ((0.0, 0.0, RADIUS), 0.0), True)}
    ended = Outcome(False, "paused: the WBC is not controlling", fault_at=T0, result_received=True)
    killed = scenario_metrics.fault_scenario_metrics(bag, scenario, robot, Fault("dock", 0.5, "kill_wbc", 2.0), ended)
    names = {m.name: m for m in killed}
    assert names["min_goal_ended_with_reason"].passed
    assert names["max_driver_active_after_fault"].passed and names["max_stance_foot_slide_after_fault"].passed
    assert not names["max_panel_drop_after_fault"].passed  # not recorded: nan fails
    assert "max_vacuum_fault_latency" not in names
    lost = Outcome(False, "", fault_at=T0)  # a killed planner never answers
    planner = scenario_metrics.fault_scenario_metrics(bag, scenario, robot, Fault("dock", 0.5, "kill_planner"), lost)
    assert "min_goal_ended_with_reason" not in {m.name for m in planner}
    silent = scenario_metrics.fault_scenario_metrics(bag, scenario, robot, Fault("dock", 0.5, "estop"), lost)
    assert not {m.name: m for m in silent}["min_goal_ended_with_reason"].passed  # no result: no reason
    leak = scenario_metrics.fault_scenario_metrics(bag, scenario, robot, Fault("lift", 1.0, "vacuum_leak"), ended)
    leak_names = {m.name for m in leak}
    assert "max_vacuum_fault_latency" in leak_names and "max_panel_drop_after_fault" not in leak_names
