"""Message <-> core conversions of the wbc node (the only module that knows both)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from builtin_interfaces.msg import Time
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from curtainbot_msgs.msg import (
    ContactForce,
    EndEffectorTarget,
    JointCommand,
    SwingFootTargets,
    TaskError,
    TrunkTarget,
    WbcLevelStatus,
    WbcStatus,
)
from curtainbot_wbc.controller import CommandMode, WbcCommand, WbcTargets
from curtainbot_wbc.dynamics import RobotState
from curtainbot_wbc.exceptions import InvalidInputError
from curtainbot_wbc.tasks import FootTarget, FrameTarget


def stamp_seconds(stamp: Time) -> float:
    return stamp.sec + 1e-9 * stamp.nanosec


def _vector(v) -> np.ndarray:
    return np.array((v.x, v.y, v.z), dtype=float)


def quaternion_to_rotation(q) -> np.ndarray:
    """Rotation matrix of a geometry_msgs quaternion, normalized; rejects a zero or
    non-finite quaternion."""
    norm = math.sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w)
    if not math.isfinite(norm) or norm < 1e-6:
        raise InvalidInputError(f"quaternion ({q.x}, {q.y}, {q.z}, {q.w}) is zero or non-finite")
    return pin.Quaternion(q.w / norm, q.x / norm, q.y / norm, q.z / norm).toRotationMatrix()


def frame_target(msg: TrunkTarget | EndEffectorTarget) -> FrameTarget:
    return FrameTarget(
        position=_vector(msg.pose.position),
        rotation=quaternion_to_rotation(msg.pose.orientation),
        linear_velocity=_vector(msg.twist.linear),
        angular_velocity=_vector(msg.twist.angular),
        linear_acceleration=_vector(msg.accel.linear),
        angular_acceleration=_vector(msg.accel.angular),
    )


def foot_targets(msg: SwingFootTargets, leg_names: tuple[str, ...]) -> list[FootTarget]:
    """The six feet in leg order; the message must name each leg once."""
    by_name = {foot.leg_name: foot for foot in msg.feet}
    if sorted(by_name) != sorted(leg_names):
        raise InvalidInputError(f"swing_foot_targets: expected legs {', '.join(leg_names)}, got {sorted(by_name)}")
    return [
        FootTarget(bool(f.in_contact), _vector(f.position), _vector(f.velocity), _vector(f.acceleration))
        for f in (by_name[name] for name in leg_names)
    ]


def targets(
    trunk: TrunkTarget, end_effector: EndEffectorTarget, feet: SwingFootTargets, leg_names: tuple[str, ...]
) -> WbcTargets:
    return WbcTargets(
        frame_target(trunk), frame_target(end_effector), foot_targets(feet, leg_names), float(end_effector.payload_mass)
    )


class JointStateIndex:
    """Maps a JointState's names to the canonical joint order (cached per name list)."""

    def __init__(self, joint_names: tuple[str, ...]) -> None:
        self.joint_names = joint_names
        self._names: list[str] | None = None
        self._order: np.ndarray | None = None

    def arrays(self, msg: JointState) -> tuple[np.ndarray, np.ndarray]:
        if self._names != list(msg.name):
            index = {name: i for i, name in enumerate(msg.name)}
            missing = [n for n in self.joint_names if n not in index]
            if missing:
                raise InvalidInputError(f"joint_states: missing joints {', '.join(missing)}")
            self._names, self._order = list(msg.name), np.array([index[n] for n in self.joint_names])
        if len(msg.position) != len(msg.name) or len(msg.velocity) != len(msg.name):
            raise InvalidInputError("joint_states: position and velocity must have one entry per name")
        return np.asarray(msg.position, dtype=float)[self._order], np.asarray(msg.velocity, dtype=float)[self._order]


def robot_state(base: Odometry, joints: JointState, index: JointStateIndex) -> RobotState:
    """Odometry's twist is in its child frame (base_link), as RobotState expects."""
    pose, twist = base.pose.pose, base.twist.twist
    orientation = np.array((pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w))
    norm = float(np.linalg.norm(orientation))
    if not math.isfinite(norm) or norm < 1e-6:
        raise InvalidInputError("base_state: zero or non-finite orientation")
    positions, velocities = index.arrays(joints)
    return RobotState(
        _vector(pose.position), orientation / norm, _vector(twist.linear), _vector(twist.angular), positions, velocities
    )


def joint_command(command: WbcCommand, joint_names: tuple[str, ...], stamp: Time) -> JointCommand:
    msg = JointCommand()
    msg.header.stamp = stamp
    msg.name = list(joint_names)
    msg.position = command.joint_positions.tolist()
    msg.velocity = command.joint_velocities.tolist()
    msg.acceleration = command.joint_accelerations.tolist()
    msg.effort = command.joint_torques.tolist()
    return msg


STATUS_MODES = {
    CommandMode.CONTROLLING: WbcStatus.MODE_CONTROLLING,
    CommandMode.HOLDING: WbcStatus.MODE_HOLDING,
    CommandMode.FALLBACK: WbcStatus.MODE_FALLBACK,
}


def wbc_status(
    command: WbcCommand,
    leg_names: tuple[str, ...],
    levels: tuple[tuple[str, ...], ...],
    weights: dict[str, float],
    friction: float,
    failed_solves: int,
    stamp: Time,
) -> WbcStatus:
    msg = WbcStatus()
    msg.header.stamp = stamp
    msg.header.frame_id = "odom"
    msg.cycle_time = command.cycle_time
    for result in command.levels:
        level = WbcLevelStatus()
        level.priority = result.priority
        level.tasks = list(result.tasks)
        if not result.solved:
            level.status = WbcLevelStatus.STATUS_FAILED
        elif result.slack_norm > 1e-6:
            level.status = WbcLevelStatus.STATUS_RELAXED
        else:
            level.status = WbcLevelStatus.STATUS_SOLVED
        level.solve_time = result.solve_time
        level.slack_norm = result.slack_norm
        msg.levels.append(level)
    priority = {task: index + 2 for index, names in enumerate(levels) for task in names}
    for error in command.task_errors:
        entry = TaskError()
        entry.name = error.name
        entry.priority = priority.get(error.name, 0)
        entry.weight = weights.get(error.name, 0.0)
        entry.linear_error = error.linear
        entry.angular_error = error.angular
        msg.task_errors.append(entry)
    for leg, force in sorted(command.contact_forces.items()):
        entry = ContactForce()
        entry.leg_name = leg_names[leg]
        entry.force.x, entry.force.y, entry.force.z = (float(f) for f in force)
        normal = max(float(force[2]), 1e-9)
        entry.friction_ratio = math.hypot(force[0], force[1]) / (friction * normal)
        msg.contact_forces.append(entry)
    msg.support_margin = float(command.support_margin) if math.isfinite(command.support_margin) else -1.0e9
    msg.mode = STATUS_MODES[command.mode]
    msg.fallback_active = command.fallback_active
    msg.fallback_reason = command.fallback_reason
    msg.failed_solves = failed_solves
    return msg
