"""Conversions between the planner core's types and ROS messages (the only ROS-typed module
besides the node)."""

from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Accel, Point, Pose, Quaternion, Twist, Vector3
from nav_msgs.msg import Odometry

from curtainbot_msgs.msg import EndEffectorTarget, FootTarget, SwingFootTargets, TrunkTarget
from curtainbot_planner.rotations import quaternion_from_rotation, rotation_from_quaternion
from curtainbot_planner.target_sampling import PlanSample

WORLD_FRAME = "odom"


def vector3(values: np.ndarray) -> Vector3:
    return Vector3(x=float(values[0]), y=float(values[1]), z=float(values[2]))


def pose_message(position: np.ndarray, rotation: np.ndarray) -> Pose:
    x, y, z, w = quaternion_from_rotation(rotation)
    return Pose(
        position=Point(x=float(position[0]), y=float(position[1]), z=float(position[2])),
        orientation=Quaternion(x=float(x), y=float(y), z=float(z), w=float(w)),
    )


def pose_from_message(pose: Pose) -> tuple[np.ndarray, np.ndarray]:
    """(position [m], rotation) of a geometry_msgs/Pose; raises ValueError when not finite or
    not a rotation."""
    p = np.array([pose.position.x, pose.position.y, pose.position.z])
    q = np.array([pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w])
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(q))):
        raise ValueError("pose is not finite")
    if abs(np.linalg.norm(q) - 1.0) > 1e-3:
        raise ValueError(f"orientation is not a unit quaternion (norm {np.linalg.norm(q):.4f})")
    return p, rotation_from_quaternion(q)


def planar_velocity_from_twist(twist: Twist) -> np.ndarray:
    """(vx, vy, wz) [m/s, rad/s] of a Twist; ValueError when a component is not finite."""
    values = np.array([twist.linear.x, twist.linear.y, twist.angular.z])
    if not np.all(np.isfinite(values)):
        raise ValueError("twist is not finite")
    return values


def vector_from_message(vector: Vector3, name: str) -> np.ndarray:
    """(x, y, z) of a Vector3; ValueError naming the field when a component is not finite."""
    values = np.array([vector.x, vector.y, vector.z])
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{name} is not finite")
    return values


def heading_frame_velocity_to_world(velocity: np.ndarray, yaw: float) -> np.ndarray:
    """cmd_vel is in base_link (REP 103): rotate (vx, vy) by the heading into odom."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([c * velocity[0] - s * velocity[1], s * velocity[0] + c * velocity[1], velocity[2]])


def _fill_motion(message: TrunkTarget | EndEffectorTarget, frame, stamp: Time) -> None:
    """Header (odom), pose, twist and acceleration of a trunk or end-effector sample."""
    message.header.stamp = stamp
    message.header.frame_id = WORLD_FRAME
    message.pose = pose_message(frame.position, frame.rotation)
    message.twist = Twist(linear=vector3(frame.velocity), angular=vector3(frame.angular_velocity))
    message.accel = Accel(linear=vector3(frame.acceleration), angular=vector3(frame.angular_acceleration))


def trunk_target_message(sample: PlanSample, stamp: Time) -> TrunkTarget:
    message = TrunkTarget()
    _fill_motion(message, sample.trunk, stamp)
    return message


def end_effector_target_message(sample: PlanSample, stamp: Time) -> EndEffectorTarget:
    message = EndEffectorTarget()
    ee = sample.end_effector
    _fill_motion(message, ee, stamp)
    message.suction_on = bool(ee.suction_on)
    message.payload_mass = float(ee.payload_mass)
    message.phase = ee.phase
    return message


def swing_foot_targets_message(sample: PlanSample, stamp: Time, leg_names: list[str]) -> SwingFootTargets:
    message = SwingFootTargets()
    message.header.stamp = stamp
    message.header.frame_id = WORLD_FRAME
    feet = []
    for name, foot in zip(leg_names, sample.feet):
        feet.append(
            FootTarget(
                leg_name=name,
                in_contact=bool(foot.in_contact),
                position=Point(x=float(foot.position[0]), y=float(foot.position[1]), z=float(foot.position[2])),
                velocity=vector3(foot.velocity),
                acceleration=vector3(foot.acceleration),
            )
        )
    message.feet = feet
    return message


def base_pose_from_odometry(message: Odometry) -> tuple[np.ndarray, np.ndarray]:
    return pose_from_message(message.pose.pose)


def tilt_std_from_odometry(message: Odometry) -> float:
    """[rad] the larger of the pose's roll and pitch standard deviations (REP 103's x, y, z,
    roll, pitch, yaw covariance order); infinite for a covariance that is not one."""
    roll, pitch = message.pose.covariance[21], message.pose.covariance[28]
    if not (math.isfinite(roll) and math.isfinite(pitch)) or roll < 0.0 or pitch < 0.0:
        return math.inf
    return math.sqrt(max(roll, pitch))


def diagnostic_status(level: bytes, message: str, values: dict[str, object]) -> DiagnosticStatus:
    return DiagnosticStatus(
        level=level,
        name="planner",
        message=message,
        hardware_id="curtainbot",
        values=[KeyValue(key=k, value=str(v)) for k, v in values.items()],
    )
