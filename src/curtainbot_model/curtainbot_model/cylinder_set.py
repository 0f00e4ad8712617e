"""All 30 cylinders at once: joint vector (24) <-> cylinder vector (30).

Each cylinder acts on one joint, so the cylinder Jacobian dL/dq is one nonzero per row:
kept as index arrays, not a dense matrix. A manipulator module's three cylinders
(KL, P, Q) act on one joint together: its torque is the sum of theirs, and its angle can
be read from any of them (KL, the primary, is used).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from curtainbot_model.config import RobotConfig
from curtainbot_model.cylinder_geometry import CylinderGeometry
from curtainbot_model.exceptions import ModelError


@numba.njit(cache=True)
def _lengths_and_arms(
    q: np.ndarray, joint_index: np.ndarray, psi0: np.ndarray, ab: np.ndarray, squares: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Each cylinder's triangle at its joint's angle: L = sqrt(a^2 + b^2 + e^2 - 2 a b cos psi)
    and dL/dq = a b sin(psi) / L, psi = psi0 + q_joint."""
    lengths, arms = np.empty(joint_index.size), np.empty(joint_index.size)
    for c in range(joint_index.size):
        psi = psi0[c] + q[joint_index[c]]
        lengths[c] = math.sqrt(squares[c] - 2.0 * ab[c] * math.cos(psi))
        arms[c] = ab[c] * math.sin(psi) / lengths[c]
    return lengths, arms


@numba.njit(cache=True)
def _joint_limits(
    q: np.ndarray,
    joint_index: np.ndarray,
    psi0: np.ndarray,
    ab: np.ndarray,
    squares: np.ndarray,
    max_push: np.ndarray,
    max_pull: np.ndarray,
    max_velocity: np.ndarray,
    joints: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per joint: the sums of its cylinders' torque bounds (push and pull force times the
    moment arm) and the least of their flow-limited speeds. A kernel: the WBC calls it every
    cycle, where a dozen numpy calls on 30 values cost 25 us."""
    _, arms = _lengths_and_arms(q, joint_index, psi0, ab, squares)
    lower, upper, speeds = np.zeros(joints), np.zeros(joints), np.full(joints, np.inf)
    for c in range(arms.size):
        j = joint_index[c]
        at_push, at_pull = arms[c] * max_push[c], -arms[c] * max_pull[c]
        lower[j] += min(at_push, at_pull)
        upper[j] += max(at_push, at_pull)
        speeds[j] = min(speeds[j], max_velocity[c] / abs(arms[c]))
    return lower, upper, speeds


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
        # The triangles of all 30, as arrays for the kernels above.
        a = np.array([g.parent_radius for g in self.geometries])
        b = np.array([g.child_radius for g in self.geometries])
        self._ab = a * b
        self._squares = a**2 + b**2 + np.array([g.axial_offset for g in self.geometries]) ** 2
        self._psi0 = np.array([g.psi0 for g in self.geometries])
        primary = self.primary_cylinder  # the inverse map, per joint, from its primary cylinder
        self._primary_squares = self._squares[primary]
        self._primary_two_ab = 2.0 * self._ab[primary]
        self._primary_psi0 = self._psi0[primary]
        self._primary_sign = np.array([self.geometries[c].branch_sign for c in primary])
        self._primary_middle = np.array([self.geometries[c].range_middle for c in primary])
        self._joint_count = len(self.joint_names)
        # Compile or load the kernels here (~0.6 s a process), not in a caller's first cycle.
        middle = np.array([0.5 * (j.lower + j.upper) for j in config.joints])
        self.joint_limits(middle)
        self.lengths_and_moment_arms(middle)

    def _joint_vector(self, q: np.ndarray) -> np.ndarray:
        q = np.ascontiguousarray(q, dtype=float)  # the kernels' one compiled signature
        if q.shape != (len(self.joint_names),):
            raise ModelError(f"expected {len(self.joint_names)} joint values, got shape {q.shape}")
        return q

    def lengths(self, q: np.ndarray) -> np.ndarray:
        """Pin-to-pin lengths [m] of the 30 cylinders at joint positions q [rad]."""
        return self.lengths_and_moment_arms(q)[0]

    def moment_arms(self, q: np.ndarray) -> np.ndarray:
        """dL_c/dq_j(c) [m/rad] of the 30 cylinders (the nonzeros of the cylinder Jacobian)."""
        return self.lengths_and_moment_arms(q)[1]

    def lengths_and_moment_arms(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """`lengths` and `moment_arms` in one pass."""
        return _lengths_and_arms(self._joint_vector(q), self.joint_index, self._psi0, self._ab, self._squares)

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
        return np.bincount(self.joint_index, self.moment_arms(q) * np.asarray(forces, dtype=float), self._joint_count)

    def joint_positions(self, lengths: np.ndarray) -> np.ndarray:
        """Joint positions [rad] from the cylinder lengths [m] (primary cylinder per joint)."""
        lengths = np.asarray(lengths, dtype=float)
        if lengths.shape != (len(self.cylinder_names),):
            raise ModelError(f"expected {len(self.cylinder_names)} cylinder lengths, got shape {lengths.shape}")
        primary = lengths[self.primary_cylinder]
        cos_psi = (self._primary_squares - primary * primary) / self._primary_two_ab
        if not (np.isfinite(cos_psi).all() and (np.abs(cos_psi) <= 1.0 + 1e-12).all()):
            for c in self.primary_cylinder:  # the geometry names the cylinder that cannot reach
                self.geometries[c].joint_angle(lengths[c])
        psi = self._primary_sign * np.arccos(np.clip(cos_psi, -1.0, 1.0))
        # The branch nearest each joint range's middle (psi is defined modulo 2 pi).
        offset = psi - self._primary_psi0 - self._primary_middle
        return np.mod(offset + np.pi, 2.0 * np.pi) - np.pi + self._primary_middle

    def joint_limits(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`torque_limits` and `velocity_limits` at once (one moment-arm evaluation): the
        controller's per-cycle call."""
        return _joint_limits(
            self._joint_vector(q), self.joint_index, self._psi0, self._ab, self._squares,
            self.max_push_force, self.max_pull_force, self.max_velocity, self._joint_count,
        )  # fmt: skip

    def torque_limits(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """State-dependent joint torque bounds [N m] from the cylinder force limits.

        A joint's bounds are the sum of its cylinders' bounds: any torque between them
        can be distributed over the cylinders without exceeding a force limit.
        """
        lower, upper, _ = self.joint_limits(q)
        return lower, upper

    def velocity_limits(self, q: np.ndarray) -> np.ndarray:
        """Largest joint speed [rad/s] each joint's cylinders allow at q (flow limit)."""
        return self.joint_limits(q)[2]
