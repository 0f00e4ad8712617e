"""Tasks: each writes its least-squares rows A x = b over x = [vdot, f / f0] into its
block of the level's preallocated matrix, weighted by sqrt(weight).

A motion task asks its frame's acceleration to follow a PD law with feed-forward,
J vdot = a_des + Kp e + Kd (v_des - J v) - Jdot v, with the pose error e in the
world-aligned frame (position difference, log3 of the rotation error). Regularizers
(posture, torque, contact forces) have no frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
import pinocchio as pin

from curtainbot_wbc.config import TaskGains
from curtainbot_wbc.frame_kinematics import FrameView


@dataclass
class FrameTarget:
    """Desired motion of a frame in odom: pose, twist and acceleration (linear, angular)."""

    position: np.ndarray  # [m]
    rotation: np.ndarray  # 3 x 3
    linear_velocity: np.ndarray  # [m/s]
    angular_velocity: np.ndarray  # [rad/s]
    linear_acceleration: np.ndarray  # [m/s^2]
    angular_acceleration: np.ndarray  # [rad/s^2]

    @classmethod
    def at_rest(cls, placement: pin.SE3) -> FrameTarget:
        zero = np.zeros(3)
        return cls(placement.translation.copy(), placement.rotation.copy(), zero, zero.copy(), zero.copy(), zero.copy())


@dataclass
class FootTarget:
    """One foot: stance (in contact) or swing with position, velocity, acceleration in odom."""

    in_contact: bool
    position: np.ndarray  # [m]
    velocity: np.ndarray  # [m/s]
    acceleration: np.ndarray  # [m/s^2]


@dataclass
class TaskError:
    name: str
    linear: float  # [m] (joint-space norm [rad] for the posture)
    angular: float  # [rad]


_NO_ANGULAR = np.zeros(3)  # a position task's angular terms (its rows are linear only)


@numba.njit(cache=True)
def fill_motion_rows(
    matrix: np.ndarray,
    vector: np.ndarray,
    jacobian: np.ndarray,
    velocity: np.ndarray,
    drift: np.ndarray,
    target_position: np.ndarray,
    position: np.ndarray,
    angular_error: np.ndarray,
    linear_velocity: np.ndarray,
    angular_velocity: np.ndarray,
    linear_acceleration: np.ndarray,
    angular_acceleration: np.ndarray,
    kp: np.ndarray,
    kd: np.ndarray,
    scale: float,
) -> tuple[float, float]:
    """sqrt(w) (J vdot) = sqrt(w) (a_des + Kp e + Kd (v_des - J v) - Jdot v) into a block of
    3 (linear only) or 6 rows (linear, angular), e = (target_position - position,
    angular_error), v the generalized velocity (J v is the frame's twist: no Pinocchio
    call for it). Returns |e_linear| and |e_angular| (0 for 3 rows). One kernel instead
    of a dozen numpy calls."""
    linear_norm = angular_norm = 0.0
    for r in range(matrix.shape[0]):
        axis = r % 3
        if r < 3:
            error = target_position[axis] - position[axis]
            linear_norm += error * error
        else:
            error = angular_error[axis]
            angular_norm += error * error
        desired = linear_velocity[axis] if r < 3 else angular_velocity[axis]
        feedforward = linear_acceleration[axis] if r < 3 else angular_acceleration[axis]
        twist = 0.0
        for c in range(jacobian.shape[1]):
            matrix[r, c] = scale * jacobian[r, c]
            twist += jacobian[r, c] * velocity[c]
        vector[r] = scale * (feedforward + kp[r] * error + kd[r] * (desired - twist) - drift[r])
    return math.sqrt(linear_norm), math.sqrt(angular_norm)


def fill_frame_task(
    matrix: np.ndarray,
    vector: np.ndarray,
    frame: FrameView,
    velocity: np.ndarray,
    target: FrameTarget,
    gains: TaskGains,
    name: str,
) -> TaskError:
    """6-D pose task on one frame into a 6-row block; `velocity` is the generalized v."""
    angular_error = pin.log3(target.rotation.dot(frame.rotation.T))  # the same gemm as @, 1 us less
    linear, angular = fill_motion_rows(
        matrix, vector, frame.jacobian, velocity, frame.drift, target.position, frame.position, angular_error,
        target.linear_velocity, target.angular_velocity, target.linear_acceleration, target.angular_acceleration,
        gains.kp, gains.kd, math.sqrt(gains.weight),
    )  # fmt: skip
    return TaskError(name, linear, angular)


def fill_foot_task(
    matrix: np.ndarray,
    vector: np.ndarray,
    frame: FrameView,
    velocity: np.ndarray,
    target: FootTarget,
    gains: TaskGains,
) -> float:
    """3-D position task of one swing foot (its frame) into a 3-row block; returns the error [m]."""
    linear, _ = fill_motion_rows(
        matrix, vector, frame.jacobian, velocity, frame.drift, target.position, frame.position, _NO_ANGULAR,
        target.velocity, _NO_ANGULAR, target.acceleration, _NO_ANGULAR, gains.kp, gains.kd, math.sqrt(gains.weight),
    )  # fmt: skip
    return linear


@numba.njit(cache=True)
def _posture_rows(
    vector: np.ndarray,
    reference: np.ndarray,
    joint_q: np.ndarray,
    joint_v: np.ndarray,
    kp: float,
    kd: float,
    scale: float,
) -> float:
    """sqrt(w) (Kp (q_ref - q) - Kd qdot) into `vector`; returns |q_ref - q|."""
    total = 0.0
    for i in range(vector.size):
        error = reference[i] - joint_q[i]
        vector[i] = scale * (kp * error - kd * joint_v[i])
        total += error * error
    return math.sqrt(total)


def fill_posture_task(
    vector: np.ndarray, reference: np.ndarray, joint_q: np.ndarray, joint_v: np.ndarray, gains: TaskGains
) -> TaskError:
    """Joint accelerations towards the reference posture (PD per joint). The rows' matrix
    is a constant selection, written once by the layout."""
    norm = _posture_rows(
        vector, reference, joint_q, joint_v, float(gains.kp[0]), float(gains.kd[0]), math.sqrt(gains.weight)
    )
    return TaskError("posture", norm, 0.0)
