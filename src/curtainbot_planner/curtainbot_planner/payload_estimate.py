"""The panel mass the arm still carries, from the measured arm joint efforts.

The arm's static joint torques are affine in the mass m on ee_link:
tau(q, m) = g0(q) + m c(q), with g0 the torques of the bare arm and c the gravity-torque
column of a 1 kg panel at the payload's centre of mass (Pinocchio, on the trunk's measured
orientation). The carried mass is the least-squares m of tau_measured - g0(q) on c over
arm_1..manip_3. At the release the arm is at rest, so gravity is all the efforts carry; the
mount's clips, when they have taken the panel, carry the rest of its weight.
"""

from __future__ import annotations

import numpy as np

from curtainbot_planner.whole_body_model import WholeBodyModel

MIN_COLUMN_NORM = 1.0  # [N m / kg] below this the efforts cannot see the payload (never in the workspace)


def carried_payload_mass(
    model: WholeBodyModel, trunk_rotation: np.ndarray, arm_q: np.ndarray, arm_effort: np.ndarray
) -> float:
    """Least-squares payload mass [kg] on ee_link explaining the measured arm efforts [N m]."""
    bare = model.arm_gravity_torques(trunk_rotation, arm_q, 0.0)
    column = model.arm_gravity_torques(trunk_rotation, arm_q, 1.0) - bare
    norm = float(column @ column)
    if norm < MIN_COLUMN_NORM**2:
        raise ValueError(f"the arm's efforts do not observe the payload here (|c| = {np.sqrt(norm):.3f} N m/kg)")
    return float(column @ (np.asarray(arm_effort, dtype=float) - bare) / norm)
