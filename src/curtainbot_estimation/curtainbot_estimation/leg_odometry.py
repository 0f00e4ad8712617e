"""What the legs say about the feet, in base_link, from the joint transducers alone: each foot's
position and its covariance from the joints' noise, the support force on each foot from the
joint efforts, and how fast each foot's sphere rolls.

The support force: a leg in static balance carries its foot's ground force F through its
joints, tau = -J^T F, so F = -J^-T tau. The leg's own weight is not taken out: on a swing
leg it shows as a few hundred newtons, on a stance leg the load is thousands (the contact
detector's thresholds lie between).

The foot is a sphere (robot.yaml foot_radius) that rolls on the ground without slipping when
the leg tilts: its centre, the point the kinematics give, moves at w_foot x (r n), with n the
ground normal (odom's z) and w_foot the foot link's angular velocity. The estimator moves its
anchored foot points by that instead of reading the roll as a slip.
"""

from __future__ import annotations

import numpy as np

from curtainbot_model.config import RobotConfig
from curtainbot_model.leg_kinematics import LegKinematics


class LegOdometry:
    def __init__(self, robot: RobotConfig) -> None:
        self.legs = [LegKinematics(spec) for spec in robot.legs]
        self.leg_names = [spec.name for spec in robot.legs]
        self.foot_radius = np.array([spec.foot_radius for spec in robot.legs])
        self.joint_index = [[robot.joint_names.index(name) for name in spec.joint_names] for spec in robot.legs]

    def _leg_joints(self, values: np.ndarray, k: int) -> np.ndarray:
        return np.asarray(values, dtype=float)[self.joint_index[k]]

    def foot_positions(self, q: np.ndarray) -> np.ndarray:
        """(6, 3) [m] each foot's centre in base_link at joint positions q (robot order)."""
        return np.array([leg.foot_position_in_base(self._leg_joints(q, k)) for k, leg in enumerate(self.legs)])

    def foot_covariances(self, q: np.ndarray, joint_sigma: float) -> np.ndarray:
        """(6, 3, 3) [m^2] J diag(sigma^2) J^T: the joints' noise [rad] seen at each foot."""
        out = np.empty((len(self.legs), 3, 3))
        for k, leg in enumerate(self.legs):
            jacobian = leg.jacobian_in_base(self._leg_joints(q, k))
            out[k] = joint_sigma**2 * jacobian @ jacobian.T
        return out

    def support_forces(self, q: np.ndarray, effort: np.ndarray) -> np.ndarray:
        """(6, 3) [N] the ground's force on each foot in base_link axes, F = -J^-T tau."""
        out = np.empty((len(self.legs), 3))
        for k, leg in enumerate(self.legs):
            jacobian = leg.jacobian_in_base(self._leg_joints(q, k))
            out[k] = -np.linalg.solve(jacobian.T, self._leg_joints(effort, k))
        return out

    def foot_angular_velocities(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """(6, 3) [rad/s] each foot link's angular velocity relative to base_link, base axes: the
        coxa turns about the leg frame's z, femur and tibia about the horizontal axis normal to the
        leg's plane, (sin t1, -cos t1, 0) in the leg frame (positive angles lift the foot)."""
        out = np.empty((len(self.legs), 3))
        for k, leg in enumerate(self.legs):
            t1 = self._leg_joints(q, k)[0]
            rates = self._leg_joints(qd, k)
            pitch_axis = np.array([np.sin(t1), -np.cos(t1), 0.0])
            in_leg = np.array([0.0, 0.0, rates[0]]) + pitch_axis * (rates[1] + rates[2])
            out[k] = leg.rotation_leg_in_base @ in_leg
        return out

    def rolling_velocities(
        self, q: np.ndarray, qd: np.ndarray, rotation: np.ndarray, base_angular_velocity: np.ndarray
    ) -> np.ndarray:
        """(6, 3) [m/s] in odom: each stance foot's centre rolling on level ground, w_foot x (r z)."""
        omega = (self.foot_angular_velocities(q, qd) + base_angular_velocity) @ rotation.T  # in odom
        up = np.array([0.0, 0.0, 1.0])
        return np.cross(omega, up) * self.foot_radius[:, None]
