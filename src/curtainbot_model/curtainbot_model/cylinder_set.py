"""All 30 cylinders at once: joint vector (24) <-> cylinder vector (30).

Each cylinder acts on one joint, so the cylinder Jacobian dL/dq is one nonzero per row:
kept as index arrays, not a dense matrix. A manipulator module's three cylinders
(KL, P, Q) act on one joint together: its torque is the sum of theirs, and its angle can
be read from any of them (KL, the primary, is used).
"""

from __future__ import annotations

import numpy as np

from curtainbot_model.config import RobotConfig
from curtainbot_model.cylinder_geometry import CylinderGeometry
from curtainbot_model.exceptions import ModelError


class CylinderSet:
    """Vectorized cylinder maps in the config's canonical joint and cylinder order."""

    def __init__(self, config: RobotConfig) -> None:
        self.config = config
        self.joint_names = config.joint_names
        self.cylinder_names = config.cylinder_names
        index = {name: i for i, name in enumerate(self.joint_names)}
        self.geometries = tuple(CylinderGeometry(spec, config.joint(spec.joint)) for spec in config.cylinders)
        self.joint_index = np.array([index[spec.joint] for spec in config.cylinders])  # per cylinder
        # For each joint, the cylinder whose length defines the joint angle.
        primary = {}
        for c, spec in enumerate(config.cylinders):
            if spec.role in ("single", "kl"):
                primary[spec.joint] = c
        self.primary_cylinder = np.array([primary[name] for name in self.joint_names])
        self.retracted_length = np.array([s.retracted_length for s in config.cylinders])
        self.extended_length = np.array([s.extended_length for s in config.cylinders])
        self.max_push_force = np.array([s.max_push_force for s in config.cylinders])
        self.max_pull_force = np.array([s.max_pull_force for s in config.cylinders])
        self.max_velocity = np.array([s.max_velocity for s in config.cylinders])

    def _joint_angles_per_cylinder(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != (len(self.joint_names),):
            raise ModelError(f"expected {len(self.joint_names)} joint values, got shape {q.shape}")
        return q[self.joint_index]

    def lengths(self, q: np.ndarray) -> np.ndarray:
        """Pin-to-pin lengths [m] of the 30 cylinders at joint positions q [rad]."""
        theta = self._joint_angles_per_cylinder(q)
        return np.array([g.length(t) for g, t in zip(self.geometries, theta)])

    def moment_arms(self, q: np.ndarray) -> np.ndarray:
        """dL_c/dq_j(c) [m/rad] of the 30 cylinders (the nonzeros of the cylinder Jacobian)."""
        theta = self._joint_angles_per_cylinder(q)
        return np.array([g.moment_arm(t) for g, t in zip(self.geometries, theta)])

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Dense cylinder Jacobian dL/dq (30 x 24) [m/rad], for checks and small problems."""
        jac = np.zeros((len(self.cylinder_names), len(self.joint_names)))
        jac[np.arange(len(self.cylinder_names)), self.joint_index] = self.moment_arms(q)
        return jac

    def cylinder_velocities(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Rod velocities [m/s] from joint velocities qd [rad/s]."""
        return self.moment_arms(q) * np.asarray(qd, dtype=float)[self.joint_index]

    def joint_torques(self, q: np.ndarray, forces: np.ndarray) -> np.ndarray:
        """Joint torques [N m] from the 30 cylinder forces [N]: tau = (dL/dq)^T F."""
        tau = np.zeros(len(self.joint_names))
        np.add.at(tau, self.joint_index, self.moment_arms(q) * np.asarray(forces, dtype=float))
        return tau

    def joint_positions(self, lengths: np.ndarray) -> np.ndarray:
        """Joint positions [rad] from the cylinder lengths [m] (primary cylinder per joint)."""
        lengths = np.asarray(lengths, dtype=float)
        if lengths.shape != (len(self.cylinder_names),):
            raise ModelError(f"expected {len(self.cylinder_names)} cylinder lengths, got shape {lengths.shape}")
        return np.array([self.geometries[c].joint_angle(lengths[c]) for c in self.primary_cylinder])

    def torque_limits(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """State-dependent joint torque bounds [N m] from the cylinder force limits.

        A joint's bounds are the sum of its cylinders' bounds: any torque between them
        can be distributed over the cylinders without exceeding a force limit.
        """
        theta = self._joint_angles_per_cylinder(q)
        lower, upper = np.zeros(len(self.joint_names)), np.zeros(len(self.joint_names))
        for g, t, j in zip(self.geometries, theta, self.joint_index):
            low, high = g.torque_bounds(t)
            lower[j] += low
            upper[j] += high
        return lower, upper

    def velocity_limits(self, q: np.ndarray) -> np.ndarray:
        """Largest joint speed [rad/s] each joint's cylinders allow at q (flow limit)."""
        limits = np.full(len(self.joint_names), np.inf)
        arms = np.abs(self.moment_arms(q))
        np.minimum.at(limits, self.joint_index, self.max_velocity / arms)
        return limits
