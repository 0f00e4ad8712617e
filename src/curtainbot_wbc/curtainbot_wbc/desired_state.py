"""The desired joint state for the hydraulic position loops, integrated from the solution.

Each joint's set-point is integrated from the solved accelerations, leaking towards the
measured state so that it cannot drift away. Joint by joint, the stance legs' set-points
are not exactly what one rigid base motion over fixed contacts asks of them: on the ground
the stiff position loops then fight each other through the feet, and the fight's
tangential forces make the feet creep or stick and slip. `project_stance_legs` replaces
them by the nearest consistent set: the stance legs' offsets from the measured state that
a single base displacement (least squares over the contacts' displacements) implies with
every stance contact held still.
"""

from __future__ import annotations

import numba
import numpy as np

from curtainbot_wbc.hierarchical_qp import cholesky_solve

SINGULAR_LEG = 1e-9  # |det| of a leg's 3 x 3 contact Jacobian [m^3] below which it cannot be inverted


@numba.njit(cache=True)
def integrate_desired(
    desired_q: np.ndarray,
    desired_v: np.ndarray,
    joint_q: np.ndarray,
    joint_v: np.ndarray,
    joint_vdot: np.ndarray,
    dt: float,
    leak: float,
    lower: np.ndarray,
    upper: np.ndarray,
) -> None:
    """One period of the desired joint state, in place: from the last desired state leaked
    towards the measured one, v += vdot dt and q += v dt + vdot dt^2 / 2 inside [lower,
    upper] (a kernel: as numpy expressions this was 20 us a cycle)."""
    for i in range(desired_q.size):
        base_v = (1.0 - leak) * desired_v[i] + leak * joint_v[i]
        base_q = (1.0 - leak) * desired_q[i] + leak * joint_q[i]
        desired_v[i] = base_v + joint_vdot[i] * dt
        desired_q[i] = min(max(base_q + base_v * dt + 0.5 * dt * dt * joint_vdot[i], lower[i]), upper[i])


@numba.njit(cache=True)
def _solve3(matrix: np.ndarray, rhs: np.ndarray, out: np.ndarray) -> bool:
    """out = matrix^-1 rhs for a 3 x 3 matrix by Cramer's rule; False when it is singular."""
    a, b, c = matrix[0, 0], matrix[0, 1], matrix[0, 2]
    d, e, f = matrix[1, 0], matrix[1, 1], matrix[1, 2]
    g, h, k = matrix[2, 0], matrix[2, 1], matrix[2, 2]
    co0, co1, co2 = e * k - f * h, f * g - d * k, d * h - e * g
    det = a * co0 + b * co1 + c * co2
    if not abs(det) > SINGULAR_LEG:
        return False
    x, y, z = rhs[0], rhs[1], rhs[2]
    out[0] = (co0 * x + (c * h - b * k) * y + (b * f - c * e) * z) / det
    out[1] = (co1 * x + (a * k - c * g) * y + (c * d - a * f) * z) / det
    out[2] = (co2 * x + (b * g - a * h) * y + (a * e - b * d) * z) / det
    return True


@numba.njit(cache=True)
def project_stance_legs(
    desired: np.ndarray,
    reference: np.ndarray,
    contact_jacobian: np.ndarray,
    leg_joints: np.ndarray,
    leg_columns: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
) -> bool:
    """Make the stance legs' entries of `desired` consistent, in place.

    desired, reference: joint vectors (positions with the measured positions, or
    velocities with zeros); contact_jacobian: the stance contacts' rows (3 per foot, base
    columns 0-5 first); leg_joints / leg_columns (feet x 3): each stance leg's joints in
    `desired` and its columns in the Jacobian. With d_k the leg's offset from `reference`,
    the base displacement b minimizing sum_k |J_b,k b + J_l,k d_k|^2 is the one the legs
    imply; each leg's offset becomes -J_l,k^-1 J_b,k b, inside [lower, upper]. Returns
    False, leaving `desired` unchanged, when the legs cannot be inverted.
    """
    feet = leg_joints.shape[0]
    normal = np.zeros((6, 6))
    gradient = np.zeros(6)
    block = np.empty((3, 3))
    offset = np.empty(3)
    moved = np.empty(3)
    for k in range(feet):
        for r in range(3):
            row = 3 * k + r
            moved[r] = 0.0
            for j in range(3):
                moved[r] += contact_jacobian[row, leg_columns[k, j]] * (
                    desired[leg_joints[k, j]] - reference[leg_joints[k, j]]
                )
        for a in range(6):
            for r in range(3):
                gradient[a] += contact_jacobian[3 * k + r, a] * moved[r]
            for b in range(a + 1):
                total = 0.0
                for r in range(3):
                    total += contact_jacobian[3 * k + r, a] * contact_jacobian[3 * k + r, b]
                normal[a, b] += total
    solution, solved = cholesky_solve(normal, gradient)
    if not solved:
        return False
    base = -solution
    offsets = np.empty((feet, 3))
    for k in range(feet):
        for r in range(3):
            row = 3 * k + r
            moved[r] = 0.0  # -J_b,k b: what the leg must do to hold its contact still
            for a in range(6):
                moved[r] -= contact_jacobian[row, a] * base[a]
            for j in range(3):
                block[r, j] = contact_jacobian[row, leg_columns[k, j]]
        if not _solve3(block, moved, offset):
            return False
        for j in range(3):
            offsets[k, j] = offset[j]
    for k in range(feet):
        for j in range(3):
            i = leg_joints[k, j]
            desired[i] = min(max(reference[i] + offsets[k, j], lower[i]), upper[i])
    return True
