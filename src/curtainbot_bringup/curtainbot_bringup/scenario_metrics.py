"""A scenario's pass/fail metrics from its bag: the paper's experiments as numbers.

Plain functions of a read bag (curtainbot_bags.bag_reader) and the scenario; times are the
messages' header stamps (sim time). Ground truth comes from the simulation's /sim/* topics,
targets from the planner's streams, the rest from the graph's own topics. Each metric is
{"name", "value", "unit", "bound", "pass"}: a name starting with `min_` must reach its bound,
every other one must stay at or below it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from curtainbot_bags.metrics import pose_errors
from curtainbot_bringup import fault_metrics
from curtainbot_bringup.fault_injection import Fault
from curtainbot_model.config import RobotConfig
from curtainbot_planner.rotations import quaternion_from_rotation
from curtainbot_sim.scenarios import Scenario

GROUND_TRUTH_EE = "/sim/ee_pose"
GROUND_TRUTH_PANEL = "/sim/panel_pose"
FEET = "/sim/foot_positions"
TOUCHDOWN_SETTLE = 0.2  # [s] after touchdown before a stance foot's slip is counted
FALL_HEIGHT = 0.5  # [m] base_link below this: the robot has fallen


@dataclass(frozen=True)
class Metric:
    name: str
    value: float
    unit: str
    bound: float

    @property
    def passed(self) -> bool:
        if not math.isfinite(self.value):
            return False
        return self.value >= self.bound if self.name.startswith("min_") else self.value <= self.bound

    def as_dict(self) -> dict:
        value = self.value if math.isfinite(self.value) else None
        return {"name": self.name, "value": value, "unit": self.unit, "bound": self.bound, "pass": self.passed}


def _xyz(topic, prefix: str) -> np.ndarray:
    return np.stack([topic.field(f"{prefix}.{axis}") for axis in "xyz"], axis=-1)


def _quaternions(topic, prefix: str) -> np.ndarray:
    """(N, 4) as (w, x, y, z), normalized."""
    q = np.stack([topic.field(f"{prefix}.{axis}") for axis in "wxyz"], axis=-1)
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def _angle_between(qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
    """Rotation angle [rad] between orientations, row by row."""
    dot = np.abs(np.sum(qa * qb, axis=1))
    return 2.0 * np.arccos(np.clip(dot, 0.0, 1.0))


def _position_and_xyzw(topic) -> tuple[np.ndarray, np.ndarray]:
    """A pose message's (N, 3) positions and (N, 4) quaternions (x, y, z, w)."""
    return _xyz(topic, "pose.position"), np.stack([topic.field(f"pose.orientation.{a}") for a in "xyzw"], axis=-1)


def _tilt(q: np.ndarray) -> np.ndarray:
    """Angle [rad] between base_link's z axis and odom's z."""
    x, y = q[:, 1], q[:, 2]
    zz = 1.0 - 2.0 * (x * x + y * y)
    return np.arccos(np.clip(zz, -1.0, 1.0))


def _nearest(times: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Index of the last sample of `times` at or before each of `at` (the first one before it)."""
    return np.clip(np.searchsorted(times, at, side="right") - 1, 0, len(times) - 1)


def _yaw(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q.T
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def common_metrics(bag, robot: RobotConfig, tilt_bound_deg: float) -> list[Metric]:
    """Every run: stability margin, strokes, forces, no fall."""
    status = bag["/wbc_status"]
    controlling = ~np.asarray(status.field("fallback_active"), dtype=bool)  # a hold reports no margin
    margin = status.field("support_margin")[controlling]
    if not margin.size:
        margin = np.array([math.nan])
    cylinders = bag["/cylinder_states"]
    extension = cylinders.field("cylinders.extension")
    force = cylinders.field("cylinders.force")
    stroke = np.array([c.stroke for c in robot.cylinders])
    push = np.array([c.max_push_force for c in robot.cylinders])
    pull = np.array([c.max_pull_force for c in robot.cylinders])
    outside = np.maximum(np.maximum(-extension, extension - stroke), 0.0)
    ratio = np.where(force >= 0.0, force / push, -force / pull)
    base = bag["/base_state"]
    height = base.field("pose.pose.position.z")
    tilt = _tilt(_quaternions(base, "pose.pose.orientation"))
    return [
        Metric("min_stability_margin", float(margin.min()), "m", 0.0),
        Metric("max_cylinder_outside_stroke", float(outside.max()), "m", 0.0),
        Metric("max_cylinder_force_ratio", float(ratio.max()), "-", 1.0),
        Metric("min_base_height", float(height.min()), "m", FALL_HEIGHT),
        Metric("max_trunk_tilt_deg", math.degrees(float(tilt.max())), "deg", tilt_bound_deg),
    ]


def install_metrics(bag, scenario: Scenario, bounds: dict[str, float]) -> list[Metric]:
    """Docking accuracy against the ground truth, and how fast the trunk walked meanwhile."""
    target = bag["/end_effector_target"]
    target_t = target.stamp()
    phases = np.array(target.field("phase"))
    ee = bag[GROUND_TRUTH_EE]
    ee_t = ee.stamp()
    index = _nearest(target_t, ee_t)
    # The ground truth against the target interpolated at its stamps (as the bag report does).
    compared, position_error, angle_error = pose_errors(
        ee_t, *_position_and_xyzw(ee), target_t, *_position_and_xyzw(target)
    )
    metrics = []
    for phase in ("dock", "adjust"):
        during = compared & (phases[index] == phase)
        if not during.any():
            continue
        metrics += [
            Metric(
                f"{phase}_ee_position_rms",
                float(np.sqrt(np.mean(position_error[during] ** 2))),
                "m",
                bounds.get(f"{phase}_ee_position_rms", 0.005),
            ),
            Metric(
                f"{phase}_ee_orientation_rms_deg",
                math.degrees(float(np.sqrt(np.mean(angle_error[during] ** 2)))),
                "deg",
                bounds.get(f"{phase}_ee_orientation_rms_deg", 0.5),
            ),
        ]
    released = np.flatnonzero(phases == "release")
    goal = scenario.goal
    if released.size:
        at = _nearest(ee_t, np.array([target_t[released[0]]]))[0]
        final = float(np.linalg.norm(_xyz(ee, "pose.position")[at] - goal.target_position))
        goal_quaternion = quaternion_from_rotation(goal.target_rotation)[[3, 0, 1, 2]]  # (w, x, y, z)
        final_angle = float(_angle_between(_quaternions(ee, "pose.orientation")[at : at + 1], goal_quaternion[None])[0])
    else:
        final = final_angle = math.nan
    metrics += [
        Metric("final_docking_error", final, "m", bounds.get("final_docking_error", 0.003)),
        Metric(
            "max_panel_motion_after_release",
            _panel_motion_after(bag, target_t[released[0]]) if released.size else math.nan,
            "m",
            bounds.get("max_panel_motion_after_release", 0.003),
        ),
        Metric(
            "final_docking_orientation_error_deg",
            math.degrees(final_angle),
            "deg",
            bounds.get("final_docking_orientation_error_deg", 0.5),
        ),
    ]
    if "min_walk_speed_during_docking" in bounds:
        base = bag["/base_state"]
        base_t = base.stamp()
        docking = (phases == "align") | (phases == "dock") | (phases == "adjust")
        if docking.any():
            t0, t1 = target_t[docking][0], target_t[docking][-1]
            xy = _xyz(base, "pose.pose.position")[:, :2]
            a, b = _nearest(base_t, np.array([t0, t1]))
            speed = float(np.linalg.norm(xy[b] - xy[a]) / max(t1 - t0, 1e-9))
        else:
            speed = math.nan
        metrics.append(Metric("min_walk_speed_during_docking", speed, "m/s", bounds["min_walk_speed_during_docking"]))
    return metrics


def _panel_motion_after(bag, released_at: float) -> float:
    """[m] how far the panel (ground truth) moved from where it was at the release's start
    until the end of the run: in its clips it stays (a ceiling panel came down 155 mm with the
    arm while the docking error, judged at the release, read 1 mm)."""
    if GROUND_TRUTH_PANEL not in bag:
        return math.nan
    panel = bag[GROUND_TRUTH_PANEL]
    after = panel.stamp() >= released_at
    if not after.any():
        return math.nan
    position = _xyz(panel, "pose.position")[after]
    return float(np.linalg.norm(position - position[0], axis=1).max())


def turn_metrics(bag, scenario: Scenario, bounds: dict[str, float], sent_at: float, foot_radius: float) -> list[Metric]:
    """Fixed-point turning: heading reached, base drift, stance-foot slip."""
    base = bag["/base_state"]
    base_t = base.stamp()
    after = base_t >= sent_at
    xy = _xyz(base, "pose.pose.position")[after, :2]
    yaw = np.unwrap(_yaw(_quaternions(base, "pose.pose.orientation")[after]))
    drift = float(np.linalg.norm(xy - xy[0], axis=1).max())
    turned = float(yaw[-1] - yaw[0])
    slip = max_stance_slip(bag, foot_radius)
    return [
        Metric(
            "heading_error_deg",
            abs(math.degrees(turned - scenario.goal.angle)),
            "deg",
            bounds.get("heading_error_deg", 1.0),
        ),
        Metric("max_base_drift", drift, "m", bounds.get("max_base_drift", 0.05)),
        Metric("max_stance_foot_slip", slip, "m", bounds.get("max_stance_foot_slip", 0.01)),
    ]


def max_stance_slip(bag, foot_radius: float) -> float:
    """Largest horizontal travel, during a stance (from TOUCHDOWN_SETTLE after touchdown), of
    the foot sphere's material point that touched the ground then: a sphere that rolls moves
    its centre without slipping, the point in contact stays where it is."""
    targets = bag["/swing_foot_targets"]
    target_t = targets.stamp()
    contact = np.array([[bool(foot.in_contact) for foot in message.feet] for message in targets.messages])
    feet = bag[FEET]
    feet_t = feet.stamp()
    centres = np.array(
        [[[p.position.x, p.position.y, p.position.z] for p in message.poses] for message in feet.messages]
    )
    quaternions = np.array(
        [
            [[p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z] for p in message.poses]
            for message in feet.messages
        ]
    )
    in_contact = contact[_nearest(target_t, feet_t)]  # (N, 6) per ground-truth sample
    worst = 0.0
    for leg in range(in_contact.shape[1]):
        flags = in_contact[:, leg]
        edges = np.flatnonzero(np.diff(flags.astype(int))) + 1
        starts = np.concatenate(([0], edges))
        ends = np.concatenate((edges, [len(flags)]))
        for start, end in zip(starts, ends, strict=True):
            if not flags[start]:
                continue
            settled = np.flatnonzero(feet_t[start:end] >= feet_t[start] + TOUCHDOWN_SETTLE) + start
            if settled.size < 2:
                continue
            rotations = _rotations(quaternions[settled, leg])
            below = rotations[0].T @ np.array([0.0, 0.0, -foot_radius])  # the touching point, in the foot
            path = centres[settled, leg] + rotations @ below
            worst = max(worst, float(np.linalg.norm((path - path[0])[:, :2], axis=1).max()))
    return worst


def _rotations(q: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotation matrices of (N, 4) unit quaternions (w, x, y, z)."""
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
        ],
        axis=1,
    )


def scenario_metrics(bag, scenario: Scenario, robot: RobotConfig, success: bool, sent_at: float) -> list[Metric]:
    bounds = scenario.bounds
    metrics = [Metric("min_goal_succeeded", 1.0 if success else 0.0, "-", 1.0)]
    metrics += common_metrics(bag, robot, bounds.get("max_trunk_tilt_deg", 5.0))
    if scenario.goal.action == "install_panel":
        metrics += install_metrics(bag, scenario, bounds)
    elif scenario.goal.action == "turn_in_place":
        metrics += turn_metrics(bag, scenario, bounds, sent_at, robot.legs[0].foot_radius)
    return metrics


FAULT_BOUNDS = {  # defaults; config/scenarios.yaml gives them per scenario
    "max_panel_drop_after_fault": 0.005,
    "max_panel_offset_from_ee_after_fault": 0.005,
    "max_base_motion_after_fault": 0.010,
    "max_stance_foot_slide_after_fault": 0.005,
    "max_driver_reactivations_after_fault": 0.0,
}


def fault_scenario_metrics(bag, scenario: Scenario, robot: RobotConfig, fault: Fault, outcome) -> list[Metric]:
    """A fault run: the common metrics, then the window of `fault.observe` after the fault.
    The goal's success does not count; it must end with a reason (not for a killed planner:
    its goal is lost). `max_driver_active_after_fault` is judged when the scenario gives its
    bound; a vacuum leak is judged by its fault's latency and the stop, not by the panel."""
    bounds = {**FAULT_BOUNDS, **scenario.bounds}
    start = outcome.fault_at
    end = start + fault.observe
    metrics = common_metrics(bag, robot, bounds.get("max_trunk_tilt_deg", 5.0))
    if fault.action != "kill_planner":
        reason = 1.0 if outcome.result_received and not outcome.success and outcome.message.strip() else 0.0
        metrics.append(Metric("min_goal_ended_with_reason", reason, "-", 1.0))
    values = {
        "max_panel_drop_after_fault": (fault_metrics.max_panel_drop(bag, start, end), "m"),
        "max_panel_offset_from_ee_after_fault": (fault_metrics.max_panel_offset_from_ee(bag, start, end), "m"),
        "max_base_motion_after_fault": (fault_metrics.max_base_motion(bag, start, end), "m"),
        "max_stance_foot_slide_after_fault": (
            fault_metrics.max_stance_foot_slide(bag, start, end, robot.legs[0].foot_radius),
            "m",
        ),
        "max_driver_reactivations_after_fault": (fault_metrics.driver_reactivations(bag, start, end), "-"),
    }
    if "max_driver_active_after_fault" in bounds:
        values["max_driver_active_after_fault"] = (fault_metrics.driver_active_time(bag, start, end), "s")
    if fault.action == "vacuum_leak":
        values["max_vacuum_fault_latency"] = (fault_metrics.vacuum_fault_latency(bag, start), "s")
        bounds.setdefault("max_vacuum_fault_latency", 0.15)
    if fault.action == "vacuum_leak":  # the leak lets the panel slip by design: the fault and the stop count
        del values["max_panel_drop_after_fault"], values["max_panel_offset_from_ee_after_fault"]
    metrics += [Metric(name, value, unit, bounds[name]) for name, (value, unit) in values.items()]
    return metrics
