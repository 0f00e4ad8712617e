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

import numpy as np
import pinocchio as pin

from curtainbot_wbc.config import TaskGains
from curtainbot_wbc.dynamics import WholeBodyDynamics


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


def fill_frame_task(
    matrix: np.ndarray,
    vector: np.ndarray,
    dynamics: WholeBodyDynamics,
    frame: int,
    target: FrameTarget,
    gains: TaskGains,
    name: str,
) -> TaskError:
    """6-D pose task on one frame into a 6-row block."""
    placement = dynamics.frame_placement(frame)
    error = np.concatenate((target.position - placement.translation, pin.log3(target.rotation @ placement.rotation.T)))
    desired = np.concatenate((target.linear_velocity, target.angular_velocity))
    feedforward = np.concatenate((target.linear_acceleration, target.angular_acceleration))
    scale = math.sqrt(gains.weight)
    matrix[:, : dynamics.nv] = scale * dynamics.frame_jacobian(frame)
    vector[:] = scale * (
        feedforward
        + gains.kp * error
        + gains.kd * (desired - dynamics.frame_velocity(frame))
        - dynamics.frame_drift(frame)
    )
    return TaskError(name, math.hypot(*error[:3]), math.hypot(*error[3:]))


def fill_foot_task(
    matrix: np.ndarray,
    vector: np.ndarray,
    dynamics: WholeBodyDynamics,
    frame: int,
    target: FootTarget,
    gains: TaskGains,
) -> float:
    """3-D position task of one swing foot into a 3-row block; returns the error [m]."""
    error = target.position - dynamics.frame_placement(frame).translation
    scale = math.sqrt(gains.weight)
    matrix[:, : dynamics.nv] = scale * dynamics.frame_jacobian(frame)[:3]
    velocity = dynamics.frame_velocity(frame)[:3]
    vector[:] = scale * (
        target.acceleration
        + gains.kp * error
        + gains.kd * (target.velocity - velocity)
        - dynamics.frame_drift(frame)[:3]
    )
    return math.hypot(*error)


def fill_posture_task(
    vector: np.ndarray, reference: np.ndarray, joint_q: np.ndarray, joint_v: np.ndarray, gains: TaskGains
) -> TaskError:
    """Joint accelerations towards the reference posture (PD per joint). The rows' matrix
    is a constant selection, written once by the layout."""
    error = reference - joint_q
    vector[:] = math.sqrt(gains.weight) * (gains.kp[0] * error - gains.kd[0] * joint_v)
    return TaskError("posture", float(np.linalg.norm(error)), 0.0)


def fill_torque_task(
    matrix: np.ndarray,
    vector: np.ndarray,
    dynamics: WholeBodyDynamics,
    scaled_contact_jacobian: np.ndarray,
    gains: TaskGains,
) -> None:
    """Joint torques tau = S (M vdot + h - Jc' f) towards zero (Jc scaled by f0: x holds f / f0)."""
    scale = math.sqrt(gains.weight)
    actuated = dynamics.v_index
    matrix[:, : dynamics.nv] = scale * dynamics.mass_matrix[actuated]
    matrix[:, dynamics.nv :] = -scale * scaled_contact_jacobian[:, actuated].T
    vector[:] = -scale * dynamics.nonlinear_effects[actuated]
