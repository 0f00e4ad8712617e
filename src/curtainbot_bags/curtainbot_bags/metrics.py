"""The numbers of a run, from a bag (and the driver's CAN log): plain functions, no ROS.

`compute_metrics(bag)` returns a JSON-ready dict with one section per quantity; a section
whose topics are missing says {"recorded": False, "reason": "not recorded: ..."} and the
others are still computed. SI units throughout ([m], [rad], [N], [Pa], [s]).

Choices:
- Tracking errors compare each measured pose with the target interpolated at the measured
  pose's header stamp (linear in position, slerp in orientation) between the planner's
  samples, so the planner's sampling (100 Hz) does not show up as error; samples before
  the first or after the last target are left out. The end-effector uses the simulation's
  ground truth /sim/ee_pose when recorded, else the WBC's own task error (wbc_status);
  the trunk uses /base_state (the state estimate on the robot, the ground truth in sim).
- Stamps are header stamps (the publishers' clock: sim time in simulation); a topic whose
  stamps are all zero falls back to log time.
- Contact forces and the support margin are taken from cycles that were solved (not the
  fallback's held command).
- The real-time factor is sim time (/clock) over log time (system clock), overall and in
  1 s windows of log time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from curtainbot_bags.bag_reader import Bag, TopicData
from curtainbot_bags.can_log import CanLog, command_to_feedback
from curtainbot_bags.exceptions import BagsError
from curtainbot_model.config import RobotConfig, default_config_path, load_robot_config

RTF_WINDOW = 1.0  # [s] of log time per windowed real-time factor


@dataclass
class Analysis:
    """The metrics (JSON-ready) and the time series the plots draw."""

    metrics: dict
    series: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)


def stats(values: np.ndarray) -> dict:
    """count, mean, rms, min, median, p95, p99, max of the finite values (None when empty)."""
    values = np.asarray(values, dtype=float).ravel()
    values = values[np.isfinite(values)]
    if values.size == 0:
        return {
            "count": 0,
            "mean": None,
            "rms": None,
            "min": None,
            "median": None,
            "p95": None,
            "p99": None,
            "max": None,
        }
    return {
        "count": int(values.size),
        "mean": float(values.mean()),
        "rms": float(math.sqrt(float(np.mean(values * values)))),
        "min": float(values.min()),
        "median": float(np.median(values)),
        "p95": float(np.percentile(values, 95)),
        "p99": float(np.percentile(values, 99)),
        "max": float(values.max()),
    }


def not_recorded(*topics: str, why: str = "") -> dict:
    reason = why or "not recorded: " + ", ".join(topics)
    return {"recorded": False, "reason": reason}


def _times(data: TopicData) -> np.ndarray:
    """Header stamps [s], or log times when the publisher left the stamps at zero."""
    stamps = data.stamp()
    return stamps if np.any(stamps != 0.0) else data.log_time


def _poses(data: TopicData, prefix: str) -> tuple[np.ndarray, np.ndarray]:
    position = np.stack([data.field(f"{prefix}.position.{axis}") for axis in "xyz"], axis=1)
    quaternion = np.stack([data.field(f"{prefix}.orientation.{axis}") for axis in "xyzw"], axis=1)
    return position, quaternion


def _normalized(quaternion: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit quaternions (x, y, z, w) and the mask of the usable (non-zero, finite) ones."""
    norm = np.linalg.norm(quaternion, axis=1)
    valid = np.isfinite(norm) & (norm > 1e-9)
    unit = np.tile([0.0, 0.0, 0.0, 1.0], (len(quaternion), 1))
    unit[valid] = quaternion[valid] / norm[valid, None]
    return unit, valid


def pose_errors(
    time: np.ndarray,
    position: np.ndarray,
    quaternion: np.ndarray,
    target_time: np.ndarray,
    target_position: np.ndarray,
    target_quaternion: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(mask of the compared samples, position error [m], orientation error [rad]) of
    measured poses against the target interpolated at their times."""
    order = np.argsort(target_time, kind="stable")
    target_time, target_position, target_quaternion = (
        target_time[order],
        target_position[order],
        target_quaternion[order],
    )
    keep = np.append(np.diff(target_time) > 0.0, True)  # equal stamps: the last sample wins
    target_unit, target_valid = _normalized(target_quaternion)
    keep &= target_valid & np.all(np.isfinite(target_position), axis=1)  # unusable targets are left out
    target_time, target_position, target_unit = target_time[keep], target_position[keep], target_unit[keep]
    position_error = np.full(len(time), np.nan)
    angle_error = np.full(len(time), np.nan)
    if target_time.size == 0:
        return np.zeros(len(time), dtype=bool), position_error, angle_error
    unit, valid = _normalized(quaternion)
    inside = (time >= target_time[0]) & (time <= target_time[-1]) & valid & np.all(np.isfinite(position), axis=1)
    if not inside.any():
        return inside, position_error, angle_error
    query = time[inside]
    reference = np.stack([np.interp(query, target_time, target_position[:, k]) for k in range(3)], axis=1)
    position_error[inside] = np.linalg.norm(position[inside] - reference, axis=1)
    rotations = Rotation.from_quat(target_unit)
    reference_rotation = Slerp(target_time, rotations)(query) if len(target_time) > 1 else rotations[[0] * len(query)]
    angle_error[inside] = (reference_rotation.inv() * Rotation.from_quat(unit[inside])).magnitude()
    return inside, position_error, angle_error


def _tracking_summary(source: str, position_error: np.ndarray, angle_error: np.ndarray) -> dict:
    finite = position_error[np.isfinite(position_error)]
    finite_angle = angle_error[np.isfinite(angle_error)]
    return {
        "recorded": True,
        "source": source,
        "position_error_m": {**stats(position_error), "final": float(finite[-1]) if finite.size else None},
        "orientation_error_rad": {
            **stats(angle_error),
            "final": float(finite_angle[-1]) if finite_angle.size else None,
        },
    }


def _frame_tracking(
    bag: Bag, measured: str, measured_prefix: str, target: str, task: str, analysis: Analysis, key: str
) -> dict:
    truth, goal = bag.get(measured), bag.get(target)
    if truth is not None and goal is not None:
        position, quaternion = _poses(truth, measured_prefix)
        target_position, target_quaternion = _poses(goal, "pose")
        inside, position_error, angle_error = pose_errors(
            _times(truth), position, quaternion, _times(goal), target_position, target_quaternion
        )
        if inside.any():
            analysis.series[key] = {
                "time": truth.log_time[inside] - bag.start_time_ns * 1e-9,
                "position_error": position_error[inside],
                "orientation_error": angle_error[inside],
            }
            return _tracking_summary(f"{measured} against {target}", position_error, angle_error)
    status = bag.get("/wbc_status")
    if status is not None:
        linear, angular = _task_errors(status, task)
        if np.isfinite(linear).any():
            analysis.series[key] = {
                "time": status.log_time - bag.start_time_ns * 1e-9,
                "position_error": linear,
                "orientation_error": angular,
            }
            return _tracking_summary(f"/wbc_status task error '{task}' (the WBC's own estimate)", linear, angular)
    missing = [t for t in (measured, target) if t not in bag]
    return (
        not_recorded(*missing, "/wbc_status")
        if missing
        else not_recorded(why=f"not comparable: no sample of {measured} within the span of {target}")
    )


def _task_errors(status: TopicData, task: str) -> tuple[np.ndarray, np.ndarray]:
    linear = np.full(len(status), np.nan)
    angular = np.full(len(status), np.nan)
    for k, message in enumerate(status.messages):
        if message.fallback_active:
            continue
        for error in message.task_errors:
            if error.name == task:
                linear[k], angular[k] = error.linear_error, error.angular_error
    return linear, angular


def contact_metrics(bag: Bag, analysis: Analysis) -> dict:
    status = bag.get("/wbc_status")
    if status is None:
        return not_recorded("/wbc_status")
    solved = [m for m in status.messages if not m.fallback_active]
    time = status.log_time[[not m.fallback_active for m in status.messages]] - bag.start_time_ns * 1e-9
    legs = sorted({force.leg_name for m in solved for force in m.contact_forces})
    normal = {leg: np.full(len(solved), np.nan) for leg in legs}
    friction = np.full(len(solved), np.nan)
    margin = np.array([m.support_margin for m in solved], dtype=float)
    margin[margin < -1e8] = np.nan  # the WBC's marker for a margin it could not compute
    for k, message in enumerate(solved):
        ratios = [force.friction_ratio for force in message.contact_forces]
        friction[k] = max(ratios) if ratios else np.nan
        for force in message.contact_forces:
            normal[force.leg_name][k] = force.force.z
    analysis.series["contact"] = {
        "time": time,
        "support_margin": margin,
        **{f"normal_{leg}": normal[leg] for leg in legs},
    }
    every = np.concatenate([normal[leg] for leg in legs]) if legs else np.zeros(0)
    finite_margin = margin[np.isfinite(margin)]
    return {
        "recorded": True,
        "cycles": len(status),
        "solved_cycles": len(solved),
        "fallback_cycles": len(status) - len(solved),
        "failed_solves": int(status.messages[-1].failed_solves),
        "normal_force_n": {**stats(every), "per_leg": {leg: stats(normal[leg]) for leg in legs}},
        "friction_ratio": stats(friction),
        "support_margin_m": {**stats(margin), "final": float(finite_margin[-1]) if finite_margin.size else None},
        "negative_margin_cycles": int(np.sum(margin < 0.0)),
    }


def cylinder_metrics(bag: Bag, robot: RobotConfig, analysis: Analysis) -> tuple[dict, dict]:
    """(lengths and forces against the limits, chamber pressures) from /cylinder_states."""
    data = bag.get("/cylinder_states")
    if data is None:
        return not_recorded("/cylinder_states"), not_recorded("/cylinder_states")
    specs = {spec.name: spec for spec in robot.cylinders}
    names = [str(c.name) for c in data.messages[0].cylinders]
    try:
        fields = {
            name: data.field(f"cylinders.{name}")
            for name in ("extension", "length", "force", "pressure_a", "pressure_b", "fault_code", "state")
        }
    except BagsError as error:  # ragged: the set of cylinders changed during the bag
        return not_recorded(why=f"unusable /cylinder_states: {error}"), not_recorded(why="unusable /cylinder_states")
    if not names or fields["extension"].ndim != 2:
        return not_recorded(why="/cylinder_states has no cylinders"), not_recorded(why="/cylinder_states is empty")
    per_cylinder, pressures = {}, {}
    worst_margin, worst_use = (None, math.inf), (None, -math.inf)
    violations = {"stroke": 0, "force": 0}
    faults = {}
    for k, name in enumerate(names):
        spec = specs.get(name)
        extension, force = fields["extension"][:, k], fields["force"][:, k]
        entry = {
            "extension_min_m": float(np.nanmin(extension)),
            "extension_max_m": float(np.nanmax(extension)),
            "length_min_m": float(np.nanmin(fields["length"][:, k])),
            "length_max_m": float(np.nanmax(fields["length"][:, k])),
            "force_min_n": float(np.nanmin(force)),
            "force_max_n": float(np.nanmax(force)),
        }
        if spec is not None:
            margin = min(entry["extension_min_m"], spec.stroke - entry["extension_max_m"])
            use = max(entry["force_max_n"] / spec.max_push_force, -entry["force_min_n"] / spec.max_pull_force, 0.0)
            outside = int(np.sum((extension < 0.0) | (extension > spec.stroke)))
            overloaded = int(np.sum((force > spec.max_push_force) | (force < -spec.max_pull_force)))
            entry.update(
                stroke_m=spec.stroke,
                stroke_margin_m=float(margin),
                max_push_force_n=spec.max_push_force,
                max_pull_force_n=spec.max_pull_force,
                force_utilization=float(use),
                samples_outside_stroke=outside,
                samples_over_force=overloaded,
            )
            violations["stroke"] += outside
            violations["force"] += overloaded
            if margin < worst_margin[1]:
                worst_margin = (name, margin)
            if use > worst_use[1]:
                worst_use = (name, use)
        codes = sorted({int(c) for c in fields["fault_code"][:, k] if c})
        if codes or np.any(fields["state"][:, k] >= 4):
            faults[name] = codes
        per_cylinder[name] = entry
        pressures[name] = {
            "pressure_a_max_pa": float(np.nanmax(fields["pressure_a"][:, k])),
            "pressure_a_min_pa": float(np.nanmin(fields["pressure_a"][:, k])),
            "pressure_b_max_pa": float(np.nanmax(fields["pressure_b"][:, k])),
            "pressure_b_min_pa": float(np.nanmin(fields["pressure_b"][:, k])),
        }
    supply = robot.cylinders[0].supply_pressure if robot.cylinders else math.nan
    analysis.series["cylinders"] = {
        "names": np.array(names, dtype=object),
        "time": data.log_time - bag.start_time_ns * 1e-9,
        **fields,
    }
    lengths = {
        "recorded": True,
        "samples": len(data),
        "cushion_m": robot.cushion,
        "worst_stroke_margin": {"cylinder": worst_margin[0], "margin_m": _finite(worst_margin[1])},
        "max_force_utilization": {"cylinder": worst_use[0], "utilization": _finite(worst_use[1])},
        "samples_outside_stroke": violations["stroke"],
        "samples_over_force": violations["force"],
        "cylinders_with_faults": faults,
        "per_cylinder": per_cylinder,
    }
    high = max(pressures.items(), key=lambda item: max(item[1]["pressure_a_max_pa"], item[1]["pressure_b_max_pa"]))
    low = min(pressures.items(), key=lambda item: min(item[1]["pressure_a_min_pa"], item[1]["pressure_b_min_pa"]))
    peak = max(high[1]["pressure_a_max_pa"], high[1]["pressure_b_max_pa"])
    chamber = {
        "recorded": True,
        "supply_pressure_pa": supply,
        "max_pressure_pa": {"cylinder": high[0], "pressure_pa": peak, "over_supply": peak / supply},
        "min_pressure_pa": {
            "cylinder": low[0],
            "pressure_pa": min(low[1]["pressure_a_min_pa"], low[1]["pressure_b_min_pa"]),
        },
        "per_cylinder": pressures,
    }
    return lengths, chamber


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def wbc_timing_metrics(bag: Bag, analysis: Analysis) -> dict:
    status = bag.get("/wbc_status")
    if status is None:
        return not_recorded("/wbc_status")
    cycle = status.field("cycle_time")
    solved = np.array([not m.fallback_active for m in status.messages])
    levels: dict[int, list[float]] = {}
    tasks: dict[int, list[str]] = {}
    outcomes: dict[int, dict[str, int]] = {}
    labels = {0: "solved", 1: "relaxed", 2: "failed", 3: "skipped"}
    for message in status.messages:
        for level in message.levels:
            outcome = outcomes.setdefault(level.priority, dict.fromkeys(labels.values(), 0))
            outcome[labels.get(level.status, "solved")] += 1
            if level.status != 3:
                levels.setdefault(level.priority, []).append(level.solve_time)
            tasks.setdefault(level.priority, list(level.tasks))
    analysis.series["wbc_timing"] = {
        "cycle_time": cycle[solved],
        **{f"level_{p}": np.array(v) for p, v in levels.items()},
    }
    return {
        "recorded": True,
        "cycles": len(status),
        "cycle_time_s": stats(cycle[solved]),
        "levels": {
            str(priority): {"tasks": tasks[priority], "solve_time_s": stats(np.array(times)), **outcomes[priority]}
            for priority, times in sorted(levels.items())
        },
    }


def can_timing_metrics(can_log: CanLog | None, robot: RobotConfig, analysis: Analysis, start_time: float) -> dict:
    if can_log is None:
        return not_recorded(why="not recorded: no CAN log (the driver's can_log_file) given or found beside the bag")
    timing = command_to_feedback(can_log, len(robot.cylinders))
    if not timing:
        return not_recorded(why=f"no set-point frames (0x200 + i) in {can_log.path.name}")
    names = robot.cylinder_names
    latency = np.concatenate([t.latency for t in timing.values()])
    per_cylinder = {names[i]: stats(t.latency) for i, t in timing.items()}
    worst = max(per_cylinder.items(), key=lambda item: item[1]["p99"] or -1.0)
    analysis.series["can_timing"] = {
        "latency": latency,
        "time": np.concatenate([t.setpoint_time for t in timing.values()]) - start_time,
    }
    return {
        "recorded": True,
        "source": str(can_log.path),
        "frames": len(can_log),
        "cylinders_commanded": len(timing),
        "setpoint_to_feedback_s": stats(latency),
        "unanswered_setpoints": int(np.sum(~np.isfinite(latency))),
        "setpoint_period_s": stats(np.concatenate([t.setpoint_period for t in timing.values()])),
        "feedback_period_s": stats(np.concatenate([t.feedback_period for t in timing.values()])),
        "worst_cylinder": {"cylinder": worst[0], "p99_s": worst[1]["p99"]},
        "per_cylinder": per_cylinder,
    }


def real_time_factor_metrics(bag: Bag, analysis: Analysis) -> dict:
    clock = bag.get("/clock")
    if clock is None:
        return not_recorded("/clock", why="not recorded: /clock (a run on the real clock has no sim time)")
    sim = clock.field("clock.sec").astype(float) + 1e-9 * clock.field("clock.nanosec").astype(float)
    wall = clock.log_time
    if len(sim) < 2 or wall[-1] <= wall[0]:
        return not_recorded(why="not enough /clock messages for a real-time factor")
    overall = (sim[-1] - sim[0]) / (wall[-1] - wall[0])
    edges = np.arange(wall[0], wall[-1] + 1e-9, RTF_WINDOW)
    windowed = np.zeros(0)
    if len(edges) >= 2:
        sim_at = np.interp(edges, wall, sim)
        windowed = np.diff(sim_at) / np.diff(edges)
    analysis.series["real_time_factor"] = {"time": edges[1:] - bag.start_time_ns * 1e-9, "rtf": windowed}
    return {
        "recorded": True,
        "overall": float(overall),
        "sim_duration_s": float(sim[-1] - sim[0]),
        "wall_duration_s": float(wall[-1] - wall[0]),
        "window_s": RTF_WINDOW,
        "windowed": stats(windowed),
        "clock_went_backwards": bool(np.any(np.diff(sim) < 0.0)),
    }


def bag_summary(bag: Bag) -> dict:
    topics = {}
    for topic, msgtype in sorted(bag.types.items()):
        data = bag.topics.get(topic)
        count = len(data) if data is not None else 0
        span = (data.log_time[-1] - data.log_time[0]) if count > 1 else 0.0
        topics[topic] = {
            "type": msgtype,
            "count": count,
            "rate_hz": (count - 1) / span if span > 0 else None,
            **({"undecodable": bag.undecodable[topic]} if topic in bag.undecodable else {}),
        }
    return {
        "path": str(bag.path),
        "storage": bag.storage,
        "start_time_ns": bag.start_time_ns,
        "duration_s": bag.duration,
        "topics": topics,
    }


def analyze(bag: Bag, robot: RobotConfig | None = None, can_log: CanLog | None = None) -> Analysis:
    """Every section's metrics and the series behind the plots."""
    robot = robot if robot is not None else load_robot_config(default_config_path())
    analysis = Analysis({})

    def guarded(compute, *args):
        """A section from data it cannot use (another version of a message, say) says why."""
        try:
            return compute(*args)
        except (BagsError, AttributeError, KeyError, ValueError, IndexError, TypeError) as error:
            return not_recorded(why=f"unusable data: {type(error).__name__}: {error}")

    cylinders = guarded(cylinder_metrics, bag, robot, analysis)
    lengths, pressures = cylinders if isinstance(cylinders, tuple) else (cylinders, cylinders)
    analysis.metrics.update(
        bag=bag_summary(bag),
        end_effector_tracking=guarded(
            _frame_tracking,
            bag,
            "/sim/ee_pose",
            "pose",
            "/end_effector_target",
            "end_effector",
            analysis,
            "end_effector_tracking",
        ),
        trunk_tracking=guarded(
            _frame_tracking, bag, "/base_state", "pose.pose", "/trunk_target", "trunk", analysis, "trunk_tracking"
        ),
        contact=guarded(contact_metrics, bag, analysis),
        cylinders=lengths,
        pressures=pressures,
        wbc_timing=guarded(wbc_timing_metrics, bag, analysis),
        can_timing=guarded(can_timing_metrics, can_log, robot, analysis, bag.start_time_ns * 1e-9),
        real_time_factor=guarded(real_time_factor_metrics, bag, analysis),
    )
    return analysis


def compute_metrics(bag: Bag, robot: RobotConfig | None = None, can_log: CanLog | None = None) -> dict:
    """The run's metrics as a JSON-ready dict (see the module docstring for the sections)."""
    return analyze(bag, robot, can_log).metrics
