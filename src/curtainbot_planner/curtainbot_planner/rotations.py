"""Small rotation helpers (ZYX roll-pitch-yaw, quaternions x-y-z-w as in geometry_msgs)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin


def rotation_from_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll)."""
    return pin.rpy.rpyToMatrix(float(roll), float(pitch), float(yaw))


def rpy_from_rotation(rotation: np.ndarray) -> np.ndarray:
    return np.asarray(pin.rpy.matrixToRpy(np.asarray(rotation, dtype=float)))


def quaternion_from_rotation(rotation: np.ndarray) -> np.ndarray:
    """Unit quaternion (x, y, z, w)."""
    q = pin.Quaternion(np.asarray(rotation, dtype=float))
    q.normalize()
    return np.array([q.x, q.y, q.z, q.w])


def rotation_from_quaternion(xyzw: np.ndarray) -> np.ndarray:
    x, y, z, w = (float(v) for v in xyzw)
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not norm > 1e-9 or not math.isfinite(norm):
        raise ValueError(f"not a rotation quaternion: {xyzw}")
    return pin.Quaternion(w / norm, x / norm, y / norm, z / norm).toRotationMatrix()


def yaw_of(rotation: np.ndarray) -> float:
    return math.atan2(rotation[1, 0], rotation[0, 0])


def rotation_z(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_y(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def angle_between(rotation_a: np.ndarray, rotation_b: np.ndarray) -> float:
    """Geodesic distance [rad] between two rotations."""
    return float(np.linalg.norm(pin.log3(np.asarray(rotation_a).T @ np.asarray(rotation_b))))


def wrap_angle(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def euler_rates_to_angular(rpy: np.ndarray, rpy_dot: np.ndarray, rpy_ddot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World-frame angular velocity [rad/s] and acceleration [rad/s^2] from ZYX Euler rates.

    omega = E(pitch, yaw) rpy_dot with columns Rz Ry ex, Rz ey, ez; alpha = E rpy_ddot + dE/dt rpy_dot.
    """
    _, pitch, yaw = rpy
    _roll_d, pitch_d, yaw_d = rpy_dot
    cy, sy, cp, sp = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
    e = np.array([[cy * cp, -sy, 0.0], [sy * cp, cy, 0.0], [-sp, 0.0, 1.0]])
    de = np.array(
        [
            [-sy * cp * yaw_d - cy * sp * pitch_d, -cy * yaw_d, 0.0],
            [cy * cp * yaw_d - sy * sp * pitch_d, -sy * yaw_d, 0.0],
            [-cp * pitch_d, 0.0, 0.0],
        ]
    )
    return e @ rpy_dot, e @ rpy_ddot + de @ rpy_dot


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """3-vector cross product (numpy's general one is slow for single vectors)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])
