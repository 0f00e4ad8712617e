"""Joint angle <-> cylinder length, velocity and force for one cylinder on one revolute joint.

The pins make a triangle with the joint axis: the parent pin at radius a from the axis,
the child pin at radius b, an angle psi(theta) = psi0 + theta between them about the axis,
and an axial offset h. By the law of cosines

    L(theta)^2 = a^2 + b^2 - 2 a b cos(psi0 + theta) + h^2,

which is the paper's eqs. 6-8 for the folding arm (with h = 0 and psi0 the zero-angle
angle BAC) and the general form of its eqs. 3-4 for the manipulator modules (the paper's
sine-rule form holds only for an isosceles triangle; see the README's errata). Virtual
work gives the torque: tau = F dL/dtheta, with the moment arm

    dL/dtheta = a b sin(psi0 + theta) / L,

the paper's eqs. 9-11 (l_AB sin(angle ABC) equals it by the sine rule). All maps take
numpy arrays or floats.
"""

from __future__ import annotations

import math

import numpy as np

from curtainbot_model.config import CylinderSpec, JointSpec
from curtainbot_model.exceptions import SingularConfigurationError, UnreachableError

ArrayLike = float | np.ndarray
MIN_MOMENT_ARM = 1e-4  # [m] below this the cylinder is at dead centre


class CylinderGeometry:
    """The triangle of one cylinder's pins about its joint's axis."""

    def __init__(self, spec: CylinderSpec, joint: JointSpec) -> None:
        if spec.joint != joint.name:
            raise ValueError(f"cylinder {spec.name} drives {spec.joint}, not {joint.name}")
        self.spec = spec
        self.joint = joint
        parent = np.asarray(spec.parent_pin, dtype=float)
        child = np.asarray(spec.child_pin, dtype=float)
        self.parent_radius = math.hypot(parent[0], parent[1])  # a [m]
        self.child_radius = math.hypot(child[0], child[1])  # b [m]
        self.axial_offset = float(child[2] - parent[2])  # h [m]
        # Angle from the parent pin to the child pin about the axis, at theta = 0 [rad].
        cross = parent[0] * child[1] - parent[1] * child[0]
        self.psi0 = math.atan2(cross, float(parent[:2] @ child[:2]))
        # The joint's range must keep psi on one side of dead centre, so that the
        # inverse map is unique: record on which side.
        psi_range = self.psi0 + np.array([joint.lower, joint.upper])
        sides = np.sign(np.sin(np.linspace(psi_range[0], psi_range[1], 64)))
        if not (np.all(sides > 0) or np.all(sides < 0)):
            raise SingularConfigurationError(
                f"cylinder {spec.name}: joint {joint.name} range [{joint.lower}, {joint.upper}] rad passes "
                f"through dead centre (psi0 = {self.psi0:.4f} rad)"
            )
        self.branch_sign = float(sides[0])  # sign of sin(psi) over the joint range: the inverse's branch
        self.range_middle = 0.5 * (joint.lower + joint.upper)  # [rad] the inverse wraps angles around it

    # Position ------------------------------------------------------------------------
    def length(self, theta: ArrayLike) -> ArrayLike:
        """Pin-to-pin length L [m] at joint angle theta [rad]."""
        a, b, h = self.parent_radius, self.child_radius, self.axial_offset
        return np.sqrt(a * a + b * b + h * h - 2.0 * a * b * np.cos(self.psi0 + theta))

    def extension(self, theta: ArrayLike) -> ArrayLike:
        """Rod extension from the fully retracted length [m]; in [0, stroke] when in range."""
        return self.length(theta) - self.spec.retracted_length

    def joint_angle(self, length: ArrayLike) -> ArrayLike:
        """Joint angle theta [rad] at pin-to-pin length L [m] (the inverse of `length`).

        Raises UnreachableError when no joint angle gives this length.
        """
        a, b, h = self.parent_radius, self.child_radius, self.axial_offset
        cos_psi = (a * a + b * b + h * h - np.square(length)) / (2.0 * a * b)
        if np.any(np.abs(cos_psi) > 1.0 + 1e-12) or not np.all(np.isfinite(cos_psi)):
            raise UnreachableError(
                f"cylinder {self.spec.name}: length {length} m is outside the geometric range "
                f"[{abs(a - b):.4f}, {a + b:.4f}] m"
            )
        psi = self.branch_sign * np.arccos(np.clip(cos_psi, -1.0, 1.0))
        # The branch nearest the joint range's middle (psi is defined modulo 2 pi).
        offset = psi - self.psi0 - self.range_middle
        return np.mod(offset + math.pi, 2.0 * math.pi) - math.pi + self.range_middle

    def joint_angle_from_extension(self, extension: ArrayLike) -> ArrayLike:
        """Joint angle [rad] at a rod extension [m] from the retracted length."""
        return self.joint_angle(np.asarray(extension) + self.spec.retracted_length)

    def length_range(self, lower: float, upper: float) -> tuple[float, float]:
        """Shortest and longest length [m] over the joint interval [lower, upper] rad."""
        thetas = np.linspace(lower, upper, 257)
        lengths = self.length(thetas)
        return float(np.min(lengths)), float(np.max(lengths))

    # Velocity ------------------------------------------------------------------------
    def moment_arm(self, theta: ArrayLike) -> ArrayLike:
        """dL/dtheta [m/rad]: the cylinder's moment arm about the joint axis (signed)."""
        a, b = self.parent_radius, self.child_radius
        return a * b * np.sin(self.psi0 + theta) / self.length(theta)

    def cylinder_velocity(self, theta: ArrayLike, joint_velocity: ArrayLike) -> ArrayLike:
        """Rod velocity dL/dt [m/s] from the joint velocity [rad/s]; positive extends."""
        return self.moment_arm(theta) * joint_velocity

    def joint_velocity(self, theta: ArrayLike, cylinder_velocity: ArrayLike) -> ArrayLike:
        """Joint velocity [rad/s] from the rod velocity [m/s]."""
        return cylinder_velocity / self._checked_moment_arm(theta)

    # Force ---------------------------------------------------------------------------
    def joint_torque(self, theta: ArrayLike, force: ArrayLike) -> ArrayLike:
        """Torque about the joint axis [N m] from the cylinder force [N] (positive pushes)."""
        return self.moment_arm(theta) * force

    def cylinder_force(self, theta: ArrayLike, torque: ArrayLike) -> ArrayLike:
        """Cylinder force [N] that alone produces `torque` [N m] about the joint."""
        return torque / self._checked_moment_arm(theta)

    def torque_bounds(self, theta: ArrayLike) -> tuple[ArrayLike, ArrayLike]:
        """Smallest and largest torque [N m] this cylinder can exert at theta.

        The force lies in [-max_pull_force, max_push_force]; the moment arm's sign
        decides which end gives the larger torque.
        """
        arm = self.moment_arm(theta)
        at_push, at_pull = arm * self.spec.max_push_force, -arm * self.spec.max_pull_force
        return np.minimum(at_push, at_pull), np.maximum(at_push, at_pull)

    def _checked_moment_arm(self, theta: ArrayLike) -> ArrayLike:
        arm = self.moment_arm(theta)
        if np.any(np.abs(arm) < MIN_MOMENT_ARM):
            raise SingularConfigurationError(f"cylinder {self.spec.name}: dead centre at theta = {theta} rad")
        return arm
