"""Joint commands -> cylinder set-points, and cylinder feedback -> joint states, for all 30.

Built on curtainbot_model's geometry (CylinderSet / CylinderGeometry): lengths by the law
of cosines, velocities and forces through the moment arm dL/dtheta (virtual work). Set-
points are clamped to the stroke (less the cushion at each end), to the flow-limited
speed and to the force limits; every clamp is returned as a `Clamp` that says what was
clamped, from what, to which bound. Single-cylinder joints take F = tau / (dL/dtheta);
the manipulator modules distribute their torque over KL, P and Q (torque_allocation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from curtainbot_hydraulics.exceptions import CommandRejectedError
from curtainbot_hydraulics.torque_allocation import allocate_torque
from curtainbot_model.config import RobotConfig
from curtainbot_model.cylinder_geometry import MIN_MOMENT_ARM
from curtainbot_model.cylinder_set import CylinderSet


@dataclass(frozen=True)
class Clamp:
    """One clamped set-point value."""

    cylinder: str
    quantity: str  # "extension", "velocity", "force"
    requested: float
    clamped: float
    bound: str  # which limit

    def describe(self) -> str:
        unit = {"extension": "m", "velocity": "m/s", "force": "N"}[self.quantity]
        return (
            f"{self.cylinder} {self.quantity} {self.requested:.6g} {unit} "
            f"clamped to {self.clamped:.6g} {unit} ({self.bound})"
        )


@dataclass(frozen=True)
class CylinderSetpoints:
    """Set-points of the 30 cylinders in canonical order."""

    extension: np.ndarray  # [m] from the retracted length
    velocity: np.ndarray  # [m/s]
    force: np.ndarray  # [N] positive pushes
    clamps: tuple[Clamp, ...]
    saturated_joints: tuple[str, ...]  # modules whose torque exceeds their cylinders' capacity


@dataclass(frozen=True)
class JointFeedback:
    """Joint state from the cylinders' feedback."""

    position: np.ndarray  # [rad] 24
    velocity: np.ndarray  # [rad/s] 24
    effort: np.ndarray  # [N m] 24, from the chamber pressures through the moment arms
    cylinder_force: np.ndarray  # [N] 30: p_A A_cap - p_B A_annulus


class CylinderMapping:
    """The joint <-> cylinder maps of the whole robot."""

    def __init__(self, config: RobotConfig) -> None:
        self.config = config
        self.cylinders = CylinderSet(config)
        self.cylinder_names = config.cylinder_names
        self.joint_names = config.joint_names
        specs = config.cylinders
        self.stroke = np.array([s.stroke for s in specs])
        self.cap_area = np.array([s.cap_area for s in specs])
        self.annulus_area = np.array([s.annulus_area for s in specs])
        self.min_extension = np.full(len(specs), config.cushion)
        self.max_extension = self.stroke - config.cushion
        # Joints with several cylinders (the manipulator modules) and their cylinders.
        self.module_cylinders: dict[int, np.ndarray] = {}
        for j in range(len(self.joint_names)):
            members = np.flatnonzero(self.cylinders.joint_index == j)
            if len(members) > 1:
                self.module_cylinders[j] = members
        self.single_cylinders = np.array(
            [c for c in range(len(specs)) if self.cylinders.joint_index[c] not in self.module_cylinders]
        )

    # Commands ----------------------------------------------------------------------------
    def compute_setpoints(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> CylinderSetpoints:
        """Clamped cylinder set-points for joint positions [rad], velocities [rad/s], torques [N m]."""
        cs = self.cylinders
        clamps: list[Clamp] = []
        q, qd, tau = (np.asarray(v, dtype=float) for v in (q, qd, tau))
        lengths, arms = self.lengths_and_moment_arms(q)
        extension = lengths - cs.retracted_length
        extension = self._clamp(
            "extension", extension, self.min_extension, self.max_extension, "stroke less cushion", clamps
        )
        velocity = arms * qd[cs.joint_index]
        velocity = self._clamp("velocity", velocity, -cs.max_velocity, cs.max_velocity, "max_velocity", clamps)
        force = np.zeros(len(self.cylinder_names))
        saturated: list[str] = []
        singles = self.single_cylinders
        joint_of_single = cs.joint_index[singles]
        safe_arms = np.where(np.abs(arms[singles]) < MIN_MOMENT_ARM, np.nan, arms[singles])
        force[singles] = np.nan_to_num(tau[joint_of_single] / safe_arms, nan=0.0)
        for j, members in self.module_cylinders.items():
            result = allocate_torque(tau[j], arms[members], cs.max_push_force[members], cs.max_pull_force[members])
            force[members] = result.forces
            if result.saturated:
                saturated.append(self.joint_names[j])
        force = self._clamp("force", force, -cs.max_pull_force, cs.max_push_force, "force limit", clamps)
        return CylinderSetpoints(extension, velocity, force, tuple(clamps), tuple(saturated))

    def lengths_and_moment_arms(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pin-to-pin lengths L [m] and moment arms dL/dtheta [m/rad] of the 30 cylinders at q [rad]."""
        if q.shape != (len(self.joint_names),):
            raise CommandRejectedError(f"expected {len(self.joint_names)} joint positions, got shape {q.shape}")
        return self.cylinders.lengths_and_moment_arms(q)

    def _clamp(
        self, quantity: str, values: np.ndarray, lower: np.ndarray, upper: np.ndarray, bound: str, clamps: list[Clamp]
    ) -> np.ndarray:
        clamped = np.clip(values, lower, upper)
        for c in np.flatnonzero(clamped != values):
            side = "upper" if values[c] > upper[c] else "lower"
            clamps.append(
                Clamp(self.cylinder_names[c], quantity, float(values[c]), float(clamped[c]), f"{side} {bound}")
            )
        return clamped

    # Feedback ----------------------------------------------------------------------------
    def piston_forces(self, pressure_a: np.ndarray, pressure_b: np.ndarray) -> np.ndarray:
        """Net piston forces [N] from the chamber pressures [Pa]: p_A A_cap - p_B A_annulus."""
        return np.asarray(pressure_a) * self.cap_area - np.asarray(pressure_b) * self.annulus_area

    def compute_joint_feedback(
        self, extension: np.ndarray, velocity: np.ndarray, pressure_a: np.ndarray, pressure_b: np.ndarray
    ) -> JointFeedback:
        """Joint positions, velocities and efforts from the 30 cylinders' feedback.

        A joint's angle and speed come from its primary cylinder (the only one, or KL);
        its effort is the sum over its cylinders of (dL/dtheta) x force.
        """
        cs = self.cylinders
        lengths = np.asarray(extension, dtype=float) + cs.retracted_length
        position = self.joint_positions(lengths)
        _, arms = self.lengths_and_moment_arms(position)
        primary = cs.primary_cylinder
        joint_velocity = np.asarray(velocity, dtype=float)[primary] / arms[primary]
        force = self.piston_forces(pressure_a, pressure_b)
        effort = np.bincount(cs.joint_index, arms * force, len(self.joint_names))
        return JointFeedback(position, joint_velocity, effort, force)

    def joint_positions(self, lengths: np.ndarray) -> np.ndarray:
        """Joint positions [rad] from the 30 pin-to-pin lengths [m] (CylinderSet's vectorized
        inverse; raises the geometry's UnreachableError for a length no angle gives)."""
        return self.cylinders.joint_positions(lengths)
