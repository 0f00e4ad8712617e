"""Leg odometry against Pinocchio on the URDF generated from the same robot.yaml: foot
positions, the support force's statics and the foot links' angular velocities."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from curtainbot_estimation.leg_odometry import LegOdometry
from curtainbot_model.config import RobotConfig, default_config_path, load_robot_config
from curtainbot_model.urdf_generator import build_urdf

pytestmark = pytest.mark.timeout(60)


@pytest.fixture(scope="module")
def robot() -> RobotConfig:
    return load_robot_config(default_config_path())


@pytest.fixture(scope="module")
def model(robot):
    """Fixed base: base_link is Pinocchio's universe, so frames are in base_link."""
    pin_model = pin.buildModelFromXML(build_urdf(robot))
    return pin_model, pin_model.createData()


def _joint_vector(robot, pin_model, q_robot: np.ndarray) -> np.ndarray:
    q = pin.neutral(pin_model)
    for name, value in zip(robot.joint_names, q_robot, strict=True):
        q[pin_model.joints[pin_model.getJointId(name)].idx_q] = value
    return q


def _random_q(robot, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.array([rng.uniform(j.lower, j.upper) for j in robot.joints])


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_feet_and_their_angular_velocities_are_pinocchios(robot, model, seed: int) -> None:
    pin_model, data = model
    legs = LegOdometry(robot)
    q_robot = _random_q(robot, seed)
    qd_robot = np.random.default_rng(seed + 1).normal(0.0, 0.3, len(q_robot))
    q = _joint_vector(robot, pin_model, q_robot)
    v = np.zeros(pin_model.nv)
    for name, rate in zip(robot.joint_names, qd_robot, strict=True):
        v[pin_model.joints[pin_model.getJointId(name)].idx_v] = rate
    pin.forwardKinematics(pin_model, data, q, v)
    pin.updateFramePlacements(pin_model, data)
    feet = legs.foot_positions(q_robot)
    omega = legs.foot_angular_velocities(q_robot, qd_robot)
    for k, spec in enumerate(robot.legs):
        frame = pin_model.getFrameId(spec.foot_frame)
        np.testing.assert_allclose(feet[k], data.oMf[frame].translation, atol=1e-9)
        velocity = pin.getFrameVelocity(pin_model, data, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(omega[k], velocity.angular, atol=1e-9)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_the_support_force_is_the_statics_of_the_legs_jacobian(robot, model, seed: int) -> None:
    """tau = -J^T F with Pinocchio's foot Jacobian; the support force recovers F."""
    pin_model, data = model
    legs = LegOdometry(robot)
    q_robot = _random_q(robot, seed)
    forces = np.random.default_rng(seed + 2).normal(0.0, 2000.0, (6, 3))
    q = _joint_vector(robot, pin_model, q_robot)
    pin.computeJointJacobians(pin_model, data, q)
    pin.updateFramePlacements(pin_model, data)
    effort = np.zeros(len(robot.joint_names))
    for k, spec in enumerate(robot.legs):
        frame = pin_model.getFrameId(spec.foot_frame)
        jacobian = pin.getFrameJacobian(pin_model, data, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
        tau = -jacobian.T @ forces[k]
        for name in spec.joint_names:
            joint = pin_model.joints[pin_model.getJointId(name)]
            effort[robot.joint_names.index(name)] = tau[joint.idx_v]
    usable = [k for k, spec in enumerate(robot.legs) if abs(np.linalg.det(legs.legs[k].jacobian_in_base(
        q_robot[[robot.joint_names.index(n) for n in spec.joint_names]]))) > 1e-3]  # fmt: skip
    np.testing.assert_allclose(legs.support_forces(q_robot, effort)[usable], forces[usable], rtol=1e-6, atol=1e-3)


def test_a_rolling_foot_moves_by_its_radius_times_the_tilt(robot) -> None:
    """Only the femur turning (tibia fixed): the foot link pitches at qd about the leg's pitch
    axis and its sphere's centre moves r qd sideways of that axis, horizontally."""
    legs = LegOdometry(robot)
    q = np.array([0.5 * (j.lower + j.upper) for j in robot.joints])
    qd = np.zeros_like(q)
    femur = robot.joint_names.index(robot.legs[0].joint_names[1])
    qd[femur] = 0.1
    velocity = legs.rolling_velocities(q, qd, np.eye(3), np.zeros(3))
    assert np.linalg.norm(velocity[0]) == pytest.approx(robot.legs[0].foot_radius * 0.1)
    assert velocity[0][2] == 0.0 and np.all(velocity[1:] == 0.0)
