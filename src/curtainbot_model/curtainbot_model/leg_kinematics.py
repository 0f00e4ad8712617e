"""Leg kinematics of the paper's D-H model (eqs. 12-20), with each leg's mounting transform.

In the leg frame (origin on the coxa axis, x along the leg at coxa angle 0, z up), with
a1, a2, a3 the coxa, femur and tibia lengths and s = a1 + a2 cos(t2) + a3 cos(t2 + t3),
the foot is at (eq. 18)

    p = (cos(t1) s, sin(t1) s, a2 sin(t2) + a3 sin(t2 + t3)).

The closed-form inverse (eq. 20) is implemented in its quadrant-safe form: atan2 instead
of arctan(Py/Px), and atan2(Pz, r - a1) instead of arcsin(Pz / sqrt(tau + a1^2)), which
the paper's form equals only when the foot is outside the coxa (r >= a1); see the
README's errata. The tibia takes the paper's knee-up branch (t3 <= 0).
"""

from __future__ import annotations

import math

import numpy as np

from curtainbot_model.config import LegSpec
from curtainbot_model.exceptions import JointLimitError, SingularConfigurationError, UnreachableError

SINGULAR_TOLERANCE = 1e-9  # |cos(t3)| this close to 1: leg fully stretched or folded
AXIS_TOLERANCE = 1e-9  # [m] foot this close to the coxa axis: t1 undefined


class LegKinematics:
    """Forward and inverse kinematics and the Jacobian of one 3-DOF leg."""

    def __init__(self, spec: LegSpec) -> None:
        self.spec = spec
        self.a1, self.a2, self.a3 = spec.coxa_length, spec.femur_length, spec.tibia_length
        c, s = math.cos(spec.mount_yaw), math.sin(spec.mount_yaw)
        self.rotation_leg_in_base = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        self.position_leg_in_base = np.asarray(spec.mount_xyz, dtype=float)
        self.lower = np.asarray(spec.lower, dtype=float)
        self.upper = np.asarray(spec.upper, dtype=float)

    # Forward -------------------------------------------------------------------------
    def foot_position_in_leg(self, q: np.ndarray) -> np.ndarray:
        """Foot position [m] in the leg frame at joint angles q = (t1, t2, t3) [rad]."""
        t1, t2, t3 = q
        reach = self.a1 + self.a2 * math.cos(t2) + self.a3 * math.cos(t2 + t3)
        height = self.a2 * math.sin(t2) + self.a3 * math.sin(t2 + t3)
        return np.array([math.cos(t1) * reach, math.sin(t1) * reach, height])

    def foot_position_in_base(self, q: np.ndarray) -> np.ndarray:
        """Foot position [m] in base_link."""
        return self.position_leg_in_base + self.rotation_leg_in_base @ self.foot_position_in_leg(q)

    def jacobian_in_leg(self, q: np.ndarray) -> np.ndarray:
        """d(foot position in leg frame)/dq (3 x 3) [m/rad]."""
        t1, t2, t3 = q
        c1, s1 = math.cos(t1), math.sin(t1)
        reach = self.a1 + self.a2 * math.cos(t2) + self.a3 * math.cos(t2 + t3)
        d_reach_2 = -self.a2 * math.sin(t2) - self.a3 * math.sin(t2 + t3)
        d_reach_3 = -self.a3 * math.sin(t2 + t3)
        d_height_2 = self.a2 * math.cos(t2) + self.a3 * math.cos(t2 + t3)
        d_height_3 = self.a3 * math.cos(t2 + t3)
        return np.array(
            [
                [-s1 * reach, c1 * d_reach_2, c1 * d_reach_3],
                [c1 * reach, s1 * d_reach_2, s1 * d_reach_3],
                [0.0, d_height_2, d_height_3],
            ]
        )

    def jacobian_in_base(self, q: np.ndarray) -> np.ndarray:
        """d(foot position in base_link)/dq (3 x 3) [m/rad]."""
        return self.rotation_leg_in_base @ self.jacobian_in_leg(q)

    # Inverse -------------------------------------------------------------------------
    def inverse_in_leg(self, position: np.ndarray, check_limits: bool = True) -> np.ndarray:
        """Joint angles [rad] that put the foot at `position` [m] in the leg frame.

        Raises UnreachableError outside the workspace, SingularConfigurationError on the
        coxa axis or at a stretched / folded knee, and JointLimitError (an
        UnreachableError) when `check_limits` and the solution is outside the limits.
        """
        px, py, pz = (float(x) for x in position)
        if not all(math.isfinite(x) for x in (px, py, pz)):
            raise UnreachableError(f"{self.spec.name}: non-finite foot target {position}")
        radial = math.hypot(px, py)
        if radial < AXIS_TOLERANCE:
            raise SingularConfigurationError(f"{self.spec.name}: foot target {position} is on the coxa axis")
        t1 = math.atan2(py, px)
        rho = radial - self.a1  # horizontal distance from the femur joint
        cos_t3 = (rho * rho + pz * pz - self.a2**2 - self.a3**2) / (2.0 * self.a2 * self.a3)
        if abs(cos_t3) > 1.0 + SINGULAR_TOLERANCE:
            distance = math.hypot(rho, pz)
            raise UnreachableError(
                f"{self.spec.name}: foot target {np.round(position, 4).tolist()} m is {distance:.4f} m from the "
                f"femur joint; reachable is [{abs(self.a2 - self.a3):.4f}, {self.a2 + self.a3:.4f}] m"
            )
        if abs(cos_t3) > 1.0 - SINGULAR_TOLERANCE:
            raise SingularConfigurationError(f"{self.spec.name}: foot target {position} stretches or folds the leg")
        t3 = -math.acos(cos_t3)
        t2 = math.atan2(pz, rho) - math.atan2(self.a3 * math.sin(t3), self.a2 + self.a3 * math.cos(t3))
        q = np.array([t1, t2, t3])
        if check_limits:
            self.check_limits(q)
        return q

    def inverse_in_base(self, position: np.ndarray, check_limits: bool = True) -> np.ndarray:
        """Joint angles [rad] that put the foot at `position` [m] in base_link."""
        in_leg = self.rotation_leg_in_base.T @ (np.asarray(position, dtype=float) - self.position_leg_in_base)
        return self.inverse_in_leg(in_leg, check_limits)

    def check_limits(self, q: np.ndarray) -> None:
        """Raise JointLimitError naming the first joint of q outside its limits."""
        for name, value, lower, upper in zip(self.spec.joint_names, q, self.lower, self.upper):
            if not lower - 1e-12 <= value <= upper + 1e-12:
                raise JointLimitError(
                    f"{name}: {value:.4f} rad is outside [{lower:.4f}, {upper:.4f}] rad", name, value, lower, upper
                )
