"""The 30-cylinder maps: consistent with the single-cylinder maps, invertible, and the
state-dependent torque and speed limits honour every cylinder's force and flow limit."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from curtainbot_model.config import RobotConfig
from curtainbot_model.cylinder_set import CylinderSet
from curtainbot_model.exceptions import ModelError

FRACTIONS = st.lists(st.floats(0.0, 1.0), min_size=24, max_size=24)


@pytest.fixture(scope="module")
def cylinders(config: RobotConfig) -> CylinderSet:
    return CylinderSet(config)


def _q(config: RobotConfig, fractions) -> np.ndarray:
    lower = np.array([j.lower for j in config.joints])
    upper = np.array([j.upper for j in config.joints])
    return lower + np.asarray(fractions) * (upper - lower)


@settings(max_examples=100, deadline=None)
@given(fractions=FRACTIONS)
def test_lengths_invert_and_stay_in_stroke(config: RobotConfig, cylinders: CylinderSet, fractions) -> None:
    q = _q(config, fractions)
    lengths = cylinders.lengths(q)
    assert np.all(lengths >= cylinders.retracted_length + config.cushion - 1e-9)
    assert np.all(lengths <= cylinders.extended_length - config.cushion + 1e-9)
    np.testing.assert_allclose(cylinders.joint_positions(lengths), q, atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(fractions=FRACTIONS, seed=st.integers(0, 2**16))
def test_torques_are_the_jacobian_transpose_by_virtual_work(
    config: RobotConfig, cylinders: CylinderSet, fractions, seed: int
) -> None:
    """tau . dq = F . dL for a small joint displacement (finite differences)."""
    q = _q(config, fractions)
    rng = np.random.default_rng(seed)
    forces = rng.uniform(-cylinders.max_pull_force, cylinders.max_push_force)
    dq = 1e-7 * rng.standard_normal(24)
    work_cylinders = forces @ (cylinders.lengths(q + dq / 2) - cylinders.lengths(q - dq / 2))
    assert cylinders.joint_torques(q, forces) @ dq == pytest.approx(work_cylinders, rel=1e-5, abs=1e-9)
    np.testing.assert_allclose(cylinders.jacobian(q).T @ forces, cylinders.joint_torques(q, forces))


@settings(max_examples=100, deadline=None)
@given(fractions=FRACTIONS, seed=st.integers(0, 2**16))
def test_torque_limits_bound_every_admissible_force(
    config: RobotConfig, cylinders: CylinderSet, fractions, seed: int
) -> None:
    q = _q(config, fractions)
    lower, upper = cylinders.torque_limits(q)
    forces = np.random.default_rng(seed).uniform(-cylinders.max_pull_force, cylinders.max_push_force)
    tau = cylinders.joint_torques(q, forces)
    assert np.all(tau >= lower - 1e-6) and np.all(tau <= upper + 1e-6)
    # The bounds are attained: each cylinder at the force end that pushes the torque up.
    arms = cylinders.moment_arms(q)
    extreme = np.where(arms > 0, cylinders.max_push_force, -cylinders.max_pull_force)
    np.testing.assert_allclose(cylinders.joint_torques(q, extreme), upper, rtol=1e-12)


@settings(max_examples=100, deadline=None)
@given(fractions=FRACTIONS)
def test_velocity_limits_respect_each_cylinders_flow_limit(
    config: RobotConfig, cylinders: CylinderSet, fractions
) -> None:
    q = _q(config, fractions)
    speeds = cylinders.velocity_limits(q)
    rod_speeds = np.abs(cylinders.cylinder_velocities(q, speeds))
    assert np.all(rod_speeds <= cylinders.max_velocity * (1 + 1e-12))
    assert np.any(np.isclose(rod_speeds, cylinders.max_velocity))


def test_wrongly_sized_input_is_rejected(cylinders: CylinderSet) -> None:
    with pytest.raises(ModelError, match="expected 24 joint values"):
        cylinders.lengths(np.zeros(23))
    with pytest.raises(ModelError, match="expected 30 cylinder lengths"):
        cylinders.joint_positions(np.zeros(24))
