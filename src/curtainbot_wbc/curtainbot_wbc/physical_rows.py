"""Level 1's rows (physical consistency) and the torque task, filled in place each cycle.

Numba kernels: these are some twenty small row blocks that numpy would write one call
(1-3 us) each. Layout (see controller._Layout): equality rows are the stance feet's
(3 per foot) then the six floating-base rows of the dynamics; x = [vdot, f / f0].
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def fill_physical_rows(
    mass: np.ndarray,
    nle: np.ndarray,
    contact_jacobian: np.ndarray,
    contact_drift: np.ndarray,
    v: np.ndarray,
    actuated: np.ndarray,
    force_scale: float,
    contact_damping: float,
    torque_low: np.ndarray,
    torque_high: np.ndarray,
    equalities: np.ndarray,
    equality_targets: np.ndarray,
    inequalities: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    torque_start: int,
    torque_matrix: np.ndarray,
    torque_vector: np.ndarray,
    torque_weight: float,
) -> None:
    """Stance feet do not accelerate (velocity damped): Jc vdot = -Jc_dot v - k Jc v; the
    floating-base rows M_b vdot - Jc_b' f = -h_b; the actuated rows' torque
    tau = S (M vdot + h - Jc' f) inside [torque_low, torque_high] (rows from torque_start);
    and the torque task sqrt(w) tau -> 0 (its rows written the same way)."""
    contacts, nv = contact_jacobian.shape
    for r in range(contacts):  # stance feet (their force columns stay zero)
        velocity = 0.0
        for c in range(nv):
            equalities[r, c] = contact_jacobian[r, c]
            velocity += contact_jacobian[r, c] * v[c]
        equality_targets[r] = -contact_drift[r] - contact_damping * velocity
    for i in range(6):  # floating base
        row = contacts + i
        for c in range(nv):
            equalities[row, c] = mass[i, c]
        for f in range(contacts):
            equalities[row, nv + f] = -force_scale * contact_jacobian[f, i]
        equality_targets[row] = -nle[i]
    for a in range(actuated.size):
        j, row = actuated[a], torque_start + a
        for c in range(nv):
            inequalities[row, c] = mass[j, c]
            torque_matrix[a, c] = torque_weight * mass[j, c]
        for f in range(contacts):
            inequalities[row, nv + f] = -force_scale * contact_jacobian[f, j]
            torque_matrix[a, nv + f] = -torque_weight * (force_scale * contact_jacobian[f, j])
        lower[row] = torque_low[a] - nle[j]
        upper[row] = torque_high[a] - nle[j]
        torque_vector[a] = -torque_weight * nle[j]


@numba.njit(cache=True)
def fill_acceleration_bounds(
    joint_q: np.ndarray,
    joint_v: np.ndarray,
    speed: np.ndarray,
    joint_lower: np.ndarray,
    joint_upper: np.ndarray,
    horizon: float,
    lower: np.ndarray,
    upper: np.ndarray,
    start: int,
) -> None:
    """Joint acceleration bounds (rows from `start`) that stop each joint inside its
    position limits within the horizon [s] and keep its speed inside the cylinders' flow
    limit `speed` [rad/s]. Past a limit the braking band stays feasible (bounds swapped)."""
    gain = 2.0 / horizon**2
    for i in range(joint_q.size):
        stopping = joint_q[i] + joint_v[i] * horizon
        low = max(gain * (joint_lower[i] - stopping), (-speed[i] - joint_v[i]) / horizon)
        high = min(gain * (joint_upper[i] - stopping), (speed[i] - joint_v[i]) / horizon)
        lower[start + i] = min(low, high)
        upper[start + i] = max(low, high)


@numba.njit(cache=True)
def actuated_torques(
    mass: np.ndarray,
    nle: np.ndarray,
    contact_jacobian: np.ndarray,
    actuated: np.ndarray,
    vdot: np.ndarray,
    forces: np.ndarray,
) -> np.ndarray:
    """tau = S (M vdot + h - Jc' f) [N m], forces in N."""
    torques = np.zeros(actuated.size)
    for a in range(actuated.size):
        j = actuated[a]
        total = 0.0
        for c in range(vdot.size):
            total += mass[j, c] * vdot[c]
        load = 0.0
        for f in range(forces.size):
            load += contact_jacobian[f, j] * forces[f]
        torques[a] = total + nle[j] - load
    return torques


@numba.njit(cache=True)
def all_finite(a: np.ndarray, b: np.ndarray) -> bool:
    """No NaN or inf in `a` or `b` (two np.isfinite(...).all() cost 6 us)."""
    for array in (a, b):
        for value in array:
            if not math.isfinite(value):
                return False
    return True
