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


def _contact_rows(dynamics: WholeBodyDynamics, legs: list[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    jacobian, drift, centres = np.zeros((3 * len(legs), dynamics.nv)), np.zeros(3 * len(legs)), np.zeros((len(legs), 3))
    dynamics.contact_rows(np.array(legs, dtype=np.int64), jacobian, drift, centres)
    return jacobian, drift, centres


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), legs=st.lists(st.integers(0, 5), min_size=1, max_size=6, unique=True))
def test_contact_jacobian_is_the_material_contact_points(dynamics, seed: int, legs: list[int]) -> None:
    """Each leg's three rows in `legs`' order, and its sphere centre."""
    q, v = _random_state(dynamics, seed)
    dynamics.update(q, v)
    jacobian, _, centres = _contact_rows(dynamics, legs)
    model, data, contacts = contact_point_model(dynamics, q)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    for k, leg in enumerate(legs):
        reference = pin.getFrameJacobian(model, data, contacts[leg], LWA)[:3]
        np.testing.assert_allclose(jacobian[3 * k : 3 * k + 3], reference, atol=1e-12)
        # The frame sits one radius straight below the centre.
        radius = dynamics.robot.legs[leg].foot_radius
        np.testing.assert_allclose(centres[k], data.oMf[dynamics.foot_frames[leg]].translation, atol=1e-12)
        np.testing.assert_allclose(data.oMf[contacts[leg]].translation, centres[k] - [0.0, 0.0, radius], atol=1e-12)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), leg=st.integers(0, 5))
def test_contact_drift_is_the_rolling_contacts_acceleration(dynamics, seed: int, leg: int) -> None:
    """J vdot + drift = d/dt (contact velocity): at vdot = 0, a central difference along v."""
    q, v = _random_state(dynamics, seed)
    dynamics.update(q, v)
    _, drift, _ = _contact_rows(dynamics, [leg])
    h = 1e-6
    ahead = _rolling_velocity(dynamics, pin.integrate(dynamics.model, q, v * h), v, leg)
    behind = _rolling_velocity(dynamics, pin.integrate(dynamics.model, q, -v * h), v, leg)
    np.testing.assert_allclose(drift, (ahead - behind) / (2.0 * h), atol=1e-5 * (1.0 + np.abs(drift).max()))
