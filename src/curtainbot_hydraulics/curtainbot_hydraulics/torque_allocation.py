"""Distribute a redundantly actuated joint's torque over its cylinders within force limits.

A manipulator module (paper Fig. 3, eq. 5) is driven by the primary cylinder KL on one
side and the auxiliaries P and Q on the other; the joint torque is the sum of theirs,
tau = sum_i m_i F_i, with m_i = dL_i/dtheta the signed moment arms (KL's sign is opposite
to P's and Q's: KL shortens when P and Q lengthen). Three forces for one torque leave two
degrees of freedom, which the allocation fixes by *equal utilization*:

    minimize   sum_i (F_i / c_i)^2
    subject to sum_i m_i F_i = tau,   -pull_i <= F_i <= push_i,

where c_i is cylinder i's force capacity in the direction that helps (push_i when
m_i tau > 0, else pull_i). Each cylinder then works at the utilization u_i = F_i / c_i =
lambda k_i with k_i = |m_i| c_i its torque capacity: the strongest lever carries the most,
no cylinder fights another (no internal squeeze force), and P and Q, which have the same
geometry and bore, get the same force (the paper's P = Q symmetry). When a cylinder would
exceed its limit it is held at the limit and the rest is re-distributed over the others
(water filling: exact for this separable problem). When all are at their limit the
result is the largest torque the module can give, and `saturated` says so.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from curtainbot_hydraulics.exceptions import AllocationError

MIN_TORQUE_CAPACITY = 1e-9  # [N m] a cylinder with less than this lever helps nothing
NEGLIGIBLE_TORQUE = 1e-9  # [N m] treated as zero


@dataclass(frozen=True)
class AllocationResult:
    forces: np.ndarray  # [N] per cylinder, positive pushes
    torque: float  # [N m] achieved: sum m_i F_i
    requested_torque: float  # [N m]
    saturated: bool  # the requested torque exceeds the cylinders' capacity


def allocate_torque(
    torque: float, moment_arms: np.ndarray, max_push_force: np.ndarray, max_pull_force: np.ndarray
) -> AllocationResult:
    """The equal-utilization forces [N] for `torque` [N m] over cylinders with `moment_arms` [m/rad]."""
    arms = np.asarray(moment_arms, dtype=float)
    push = np.asarray(max_push_force, dtype=float)
    pull = np.asarray(max_pull_force, dtype=float)
    torque = float(torque)
    if not np.isfinite(torque) or not np.all(np.isfinite(arms)):
        raise AllocationError(f"non-finite torque {torque} or moment arms {arms}")
    if abs(torque) < NEGLIGIBLE_TORQUE:
        return AllocationResult(np.zeros_like(arms), 0.0, torque, False)
    direction = np.sign(arms * torque)  # force sign that helps
    capacity = np.where(direction > 0, push, pull)  # [N]
    lever = np.abs(arms) * capacity  # k_i: torque capacity [N m]
    useful = lever > MIN_TORQUE_CAPACITY
    if not np.any(useful):
        raise AllocationError(f"no cylinder has a moment arm (arms {arms} m/rad)")
    target = abs(torque)
    utilization = np.zeros_like(arms)
    saturated = np.zeros(arms.shape, dtype=bool)
    free = useful.copy()
    while True:
        remaining = target - float(np.sum(lever[saturated]))
        weight = float(np.sum(lever[free] ** 2))
        if remaining <= 0.0 or weight <= 0.0:
            break
        lam = remaining / weight
        over = free & (lam * lever > 1.0)
        if not np.any(over):
            utilization[free] = lam * lever[free]
            break
        saturated |= over
        free &= ~over
    utilization[saturated] = 1.0
    forces = direction * capacity * utilization
    achieved = float(np.sum(arms * forces))
    is_saturated = abs(achieved) < target * (1.0 - 1e-9)
    return AllocationResult(forces, achieved, torque, is_saturated)
