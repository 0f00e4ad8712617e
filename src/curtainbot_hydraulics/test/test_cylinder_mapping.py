"""Joint <-> cylinder maps against first principles: pin distances, finite differences, virtual work."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from curtainbot_hydraulics.cylinder_mapping import CylinderMapping
from curtainbot_model.config import RobotConfig


def _pin_distance(spec, theta: float) -> float:
    """Distance between the pins with the child pin turned by theta about the joint axis (w)."""
    parent, child = np.asarray(spec.parent_pin), np.asarray(spec.child_pin)
    c, s = np.cos(theta), np.sin(theta)
    turned = np.array([c * child[0] - s * child[1], s * child[0] + c * child[1], child[2]])
    return float(np.linalg.norm(turned - parent))


@pytest.fixture(scope="module")
def mapping(robot: RobotConfig) -> CylinderMapping:
    return CylinderMapping(robot)


def _random_q(robot: RobotConfig, fractions) -> np.ndarray:
    return np.array([j.lower + f * (j.upper - j.lower) for j, f in zip(robot.joints, fractions)])


fractions = st.lists(st.floats(0.0, 1.0), min_size=24, max_size=24)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(f=fractions, speed=st.floats(-0.3, 0.3))
def test_setpoints_follow_the_pin_geometry(robot, mapping, f, speed) -> None:
    q = _random_q(robot, f)
    qd = np.full(24, speed)
    sp = mapping.compute_setpoints(q, qd, np.zeros(24))
    h = 1e-6
    for c, spec in enumerate(robot.cylinders):
        theta = q[robot.joint_names.index(spec.joint)]
        assert sp.extension[c] == pytest.approx(_pin_distance(spec, theta) - spec.retracted_length, abs=1e-9)
        rate = (_pin_distance(spec, theta + h) - _pin_distance(spec, theta - h)) / (2 * h) * speed
        expected = np.clip(rate, -spec.max_velocity, spec.max_velocity)
        assert sp.velocity[c] == pytest.approx(expected, abs=1e-6)
    assert np.all(sp.force == 0.0)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(f=fractions, torque=st.floats(-3000.0, 3000.0))
def test_forces_produce_the_commanded_torque_by_virtual_work(robot, mapping, f, torque) -> None:
    q = _random_q(robot, f)
    tau = np.full(24, torque)
    sp = mapping.compute_setpoints(q, np.zeros(24), tau)
    assert not sp.saturated_joints and not [c for c in sp.clamps if c.quantity == "force"]
    # tau_j = sum over the joint's cylinders of F_c dL_c/dtheta (finite differences of the pin distance).
    h = 1e-6
    achieved = np.zeros(24)
    for c, spec in enumerate(robot.cylinders):
        j = robot.joint_names.index(spec.joint)
        arm = (_pin_distance(spec, q[j] + h) - _pin_distance(spec, q[j] - h)) / (2 * h)
        achieved[j] += arm * sp.force[c]
    np.testing.assert_allclose(achieved, tau, rtol=1e-5, atol=1e-3)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(f=fractions, pa=st.floats(0.0, 2.1e7), pb=st.floats(0.0, 2.1e7))
def test_feedback_inverts_the_command_map(robot, mapping, f, pa, pb) -> None:
    q = _random_q(robot, f)
    qd = np.linspace(-0.2, 0.2, 24)
    sp = mapping.compute_setpoints(q, qd, np.zeros(24))
    feedback = mapping.compute_joint_feedback(sp.extension, sp.velocity, np.full(30, pa), np.full(30, pb))
    np.testing.assert_allclose(feedback.position, q, atol=1e-9)
    unclamped = np.abs(sp.velocity) < mapping.cylinders.max_velocity
    primary_ok = unclamped[mapping.cylinders.primary_cylinder]
    np.testing.assert_allclose(feedback.velocity[primary_ok], qd[primary_ok], atol=1e-9)
    h = 1e-6
    for j, joint in enumerate(robot.joint_names):
        expected = 0.0
        for spec in robot.cylinders:
            if spec.joint == joint:
                arm = (_pin_distance(spec, q[j] + h) - _pin_distance(spec, q[j] - h)) / (2 * h)
                expected += arm * (pa * spec.cap_area - pb * spec.annulus_area)
        assert feedback.effort[j] == pytest.approx(expected, rel=1e-5, abs=1e-3)


def test_clamps_say_what_was_clamped(robot, mapping, nominal_q) -> None:
    q = nominal_q.copy()
    j = robot.joint_names.index("leg1_femur")
    q[j] = robot.joints[j].upper + 0.3  # beyond the joint range: the length leaves the stroke
    qd = np.zeros(24)
    qd[robot.joint_names.index("arm_2")] = 5.0  # far beyond the flow limit
    tau = np.zeros(24)
    tau[robot.joint_names.index("manip_2")] = 1e6  # beyond the module's capacity
    tau[robot.joint_names.index("leg3_tibia")] = -1e6
    sp = mapping.compute_setpoints(q, qd, tau)
    text = [c.describe() for c in sp.clamps]
    assert any(t.startswith("leg1_femur_cyl extension") and "stroke" in t for t in text), text
    assert any(t.startswith("arm_2_cyl velocity") and "clamped to 0.25 m/s" in t for t in text), text
    assert any(t.startswith("leg3_tibia_cyl force") for t in text), text
    assert sp.saturated_joints == ("manip_2",)
    assert np.all(sp.extension <= mapping.max_extension) and np.all(sp.extension >= mapping.min_extension)


def test_vectorized_geometry_matches_the_model(robot, mapping, nominal_q) -> None:
    for shift in (-0.3, 0.0, 0.2):
        q = nominal_q + shift
        lengths, arms = mapping.lengths_and_moment_arms(q)
        np.testing.assert_allclose(lengths, mapping.cylinders.lengths(q), rtol=1e-12)
        np.testing.assert_allclose(arms, mapping.cylinders.moment_arms(q), rtol=1e-12, atol=1e-15)
