"""The estimator's inputs from their messages, for the node and for a bag's replay alike: any
object with the fields of sensor_msgs/Imu, sensor_msgs/JointState, SwingFootTargets or
geometry_msgs/PointStamped (rclpy's
messages, or rosbags' decoded from a bag). A message the estimator cannot use raises
ValueError with the reason."""

from __future__ import annotations

import numpy as np


def stamp_seconds(stamp) -> float:
    return stamp.sec + 1e-9 * stamp.nanosec


def imu_sample(msg) -> tuple[float, np.ndarray, np.ndarray]:
    """(stamp [s], angular velocity [rad/s], specific force [m/s^2]) in the IMU's axes."""
    w, a = msg.angular_velocity, msg.linear_acceleration
    gyro, accel = np.array([w.x, w.y, w.z], dtype=float), np.array([a.x, a.y, a.z], dtype=float)
    if not (np.all(np.isfinite(gyro)) and np.all(np.isfinite(accel))):
        raise ValueError("imu/data with a non-finite value")
    return stamp_seconds(msg.header.stamp), gyro, accel


def prism_fix(msg, frame_id: str = "map") -> tuple[float, np.ndarray]:
    """(stamp [s], position [m]) of a total station's geometry_msgs/PointStamped, in `frame_id`."""
    if msg.header.frame_id != frame_id:
        raise ValueError(f"total_station/prism in frame {msg.header.frame_id!r}, expected {frame_id!r}")
    point = np.array([msg.point.x, msg.point.y, msg.point.z], dtype=float)
    if not np.all(np.isfinite(point)):
        raise ValueError("total_station/prism with a non-finite value")
    return stamp_seconds(msg.header.stamp), point


def contact_schedule(msg) -> np.ndarray:
    """The planner's in_contact per leg (swing_foot_targets, leg order)."""
    return np.array([foot.in_contact for foot in msg.feet], dtype=bool)


class JointOrder:
    """Puts a joint state's joints in robot order (cached per name list: a driver sends one)."""

    def __init__(self, joint_names) -> None:
        self.joint_names = list(joint_names)
        self._cache: tuple[tuple[str, ...], np.ndarray] | None = None

    def arrays(self, msg) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        """(stamp [s], positions, velocities, efforts) in robot order."""
        names, n = tuple(msg.name), len(self.joint_names)
        if self._cache is None or self._cache[0] != names:
            if sorted(names) != sorted(self.joint_names):
                raise ValueError(f"joint_states with {len(names)} names, expected the robot's {n}")
            self._cache = (names, np.array([names.index(name) for name in self.joint_names]))
        order = self._cache[1]
        if not len(msg.position) == len(msg.velocity) == len(msg.effort) == n:
            raise ValueError(
                f"joint_states with {len(msg.position)} positions / {len(msg.velocity)} velocities / "
                f"{len(msg.effort)} efforts, expected {n}"
            )
        q, qd, effort = (np.asarray(v, dtype=float)[order] for v in (msg.position, msg.velocity, msg.effort))
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd)) and np.all(np.isfinite(effort))):
            raise ValueError("joint_states with a non-finite value")
        return stamp_seconds(msg.header.stamp), q, qd, effort
