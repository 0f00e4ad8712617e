"""Helpers shared by the robot-model tests (imported by name: pytest.ini puts this folder on the path)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

WORKSPACE = Path(__file__).resolve().parents[3]


def full_configuration(model: pin.Model, joint_values: dict[str, float]) -> np.ndarray:
    """Pinocchio q with the base at the origin and the named joints set."""
    q = pin.neutral(model)
    for name, value in joint_values.items():
        q[model.joints[model.getJointId(name)].idx_q] = value
    return q
