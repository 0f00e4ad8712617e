"""The stance rows act at each foot sphere's ground contact, not its centre (a stance foot
whose tibia turns rolls instead of sliding by radius x angle): the contact Jacobian against
Pinocchio's Jacobian of a frame fixed at that material point, its drift against finite
differences of the rolling contact's velocity."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from wbc_references import contact_point_model

from curtainbot_wbc.dynamics import WholeBodyDynamics

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@pytest.fixture(scope="module")
def dynamics(robot) -> WholeBodyDynamics:
    return WholeBodyDynamics(robot)


def _random_state(dynamics: WholeBodyDynamics, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    model = dynamics.model
    q = pin.neutral(model)
    q[:3] = rng.uniform(-1.0, 1.0, 3)
    q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(*rng.uniform(-0.3, 0.3, 3))).coeffs()
    joints = [dynamics.robot.joints[i] for i in range(len(dynamics.joint_names))]
    q[dynamics.q_index] = [rng.uniform(j.lower, j.upper) for j in joints]
    return q, rng.uniform(-1.0, 1.0, model.nv)


def _rolling_velocity(dynamics: WholeBodyDynamics, q: np.ndarray, v: np.ndarray, leg: int) -> np.ndarray:
    """Velocity of the sphere's lowest point as a material point: v_centre + w x (-r z)."""
    dynamics.update(q, v)
    twist = pin.getFrameVelocity(dynamics.model, dynamics.data, dynamics.foot_frames[leg], LWA).vector
    return twist[:3] + np.cross(twist[3:], [0.0, 0.0, -dynamics.robot.legs[leg].foot_radius])


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), leg=st.integers(0, 5))
def test_contact_jacobian_is_the_material_contact_points(dynamics, seed: int, leg: int) -> None:
    q, v = _random_state(dynamics, seed)
    dynamics.update(q, v)
    jacobian, _ = dynamics.contact_jacobian_and_drift(leg)
    model, data, contacts = contact_point_model(dynamics, q)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    reference = pin.getFrameJacobian(model, data, contacts[leg], LWA)[:3]
    np.testing.assert_allclose(jacobian, reference, atol=1e-12)
    # The frame sits one radius straight below the centre.
    radius = dynamics.robot.legs[leg].foot_radius
    below = dynamics.frame_placement(dynamics.foot_frames[leg]).translation - [0.0, 0.0, radius]
    np.testing.assert_allclose(data.oMf[contacts[leg]].translation, below, atol=1e-12)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), leg=st.integers(0, 5))
def test_contact_drift_is_the_rolling_contacts_acceleration(dynamics, seed: int, leg: int) -> None:
    """J vdot + drift = d/dt (contact velocity): at vdot = 0, a central difference along v."""
    q, v = _random_state(dynamics, seed)
    dynamics.update(q, v)
    _, drift = dynamics.contact_jacobian_and_drift(leg)
    drift = drift.copy()
    h = 1e-6
    ahead = _rolling_velocity(dynamics, pin.integrate(dynamics.model, q, v * h), v, leg)
    behind = _rolling_velocity(dynamics, pin.integrate(dynamics.model, q, -v * h), v, leg)
    np.testing.assert_allclose(drift, (ahead - behind) / (2.0 * h), atol=1e-5 * (1.0 + np.abs(drift).max()))


@pytest.mark.parametrize("seed", range(4))
def test_update_leaves_the_drifts_of_a_zero_acceleration_pass(dynamics: WholeBodyDynamics, seed: int) -> None:
    """update() relies on computeAllTerms leaving data.a at zero vdot: every frame's drift
    equals the one after an explicit forwardKinematics(q, v, 0) on fresh data."""
    q, v = _random_state(dynamics, seed)
    dynamics.update(q, v)
    data = dynamics.model.createData()
    pin.forwardKinematics(dynamics.model, data, q, v, np.zeros(dynamics.nv))
    pin.updateFramePlacements(dynamics.model, data)
    for frame in (*dynamics.foot_frames, dynamics.base_frame, dynamics.ee_frame):
        expected = pin.getFrameClassicalAcceleration(dynamics.model, data, frame, LWA).vector
        np.testing.assert_allclose(dynamics.frame_drift(frame), expected, rtol=1e-12, atol=1e-12)
        assert np.abs(expected).max() > 1e-3  # v != 0: a drift the test can tell apart from zero
