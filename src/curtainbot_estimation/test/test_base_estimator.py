"""The estimator on synthetic sensor streams of a standing machine (the joint states of the
model's own kinematics): start-up levelling and height, contact from leg loads with the
schedule as prior, the validity verdict on timeouts and gaps."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from curtainbot_estimation.base_estimator import BaseEstimator, EstimatorConfig, level
from curtainbot_estimation.contact import ContactDetector, ContactThresholds
from curtainbot_model.config import RobotConfig, default_config_path, load_robot_config

pytestmark = pytest.mark.timeout(60)
G = 9.81


@pytest.fixture(scope="module")
def robot() -> RobotConfig:
    return load_robot_config(default_config_path())


def standing_q(robot: RobotConfig) -> np.ndarray:
    return np.array([0.5 * (j.lower + j.upper) for j in robot.joints])


def stand_efforts(estimator: BaseEstimator, q: np.ndarray, load: float) -> np.ndarray:
    """Joint efforts of legs that each carry `load` [N] straight up (tau = -J^T F, base level)."""
    effort = np.zeros_like(q)
    for k, leg in enumerate(estimator.legs.legs):
        index = estimator.legs.joint_index[k]
        effort[index] = -leg.jacobian_in_base(q[index]).T @ np.array([0.0, 0.0, load])
    return effort


def feed(estimator: BaseEstimator, q, effort, rotation, duration: float, t0: float = 0.0, gyro_bias=None):
    """IMU at 200 Hz, joint states at 200 Hz, a standing machine."""
    gyro_bias = np.zeros(3) if gyro_bias is None else gyro_bias
    accel = rotation.T @ np.array([0.0, 0.0, G])
    for k in range(round(duration * 200)):
        t = t0 + k / 200
        estimator.on_imu(t, gyro_bias, accel)
        estimator.on_joints(t, q, np.zeros_like(q), effort)
    return t0 + duration


def test_level_recovers_roll_and_pitch() -> None:
    rotation = pin.rpy.rpyToMatrix(0.03, -0.02, 0.0)
    np.testing.assert_allclose(level(rotation.T @ np.array([0.0, 0.0, G])), rotation, atol=1e-12)


def test_start_up_levels_the_base_puts_it_at_its_height_and_learns_the_gyro_bias(robot) -> None:
    estimator = BaseEstimator(EstimatorConfig(), robot, start_xy_yaw=(1.0, -0.65, 0.3))
    q = standing_q(robot)
    tilt = pin.rpy.rpyToMatrix(0.01, -0.015, 0.0)
    bias = np.array([2e-4, -1e-4, 3e-4])
    assert estimator.estimate(0.0) is None
    t = feed(estimator, q, stand_efforts(estimator, q, 2000.0), tilt, 1.0, gyro_bias=bias)
    estimate = estimator.estimate(t - 0.005)
    assert estimate is not None and estimate.valid, estimate.problems
    expected = pin.rpy.rpyToMatrix(0.0, 0.0, 0.3) @ tilt
    assert np.linalg.norm(pin.log3(expected.T @ estimate.rotation)) < 1e-4
    feet = estimator.legs.foot_positions(q) @ expected.T
    height = np.mean(estimator.legs.foot_radius - feet[:, 2])
    np.testing.assert_allclose(estimate.position, [1.0, -0.65, height], atol=1e-4)
    np.testing.assert_allclose(estimator.ekf.gyro_bias, bias, atol=1e-5)
    assert estimate.in_contact.all() and np.linalg.norm(estimate.linear_velocity) < 1e-4


def test_no_imu_no_joints_or_a_gap_makes_the_estimate_invalid(robot) -> None:
    estimator = BaseEstimator(EstimatorConfig(), robot)
    q = standing_q(robot)
    t = feed(estimator, q, stand_efforts(estimator, q, 2000.0), np.eye(3), 1.0)
    assert estimator.estimate(t).valid
    problems = estimator.estimate(t + 0.2).problems
    assert any("no IMU sample" in p for p in problems) and any("no joint state" in p for p in problems)
    estimator.on_imu(t + 0.2, np.zeros(3), np.array([0.0, 0.0, G]))  # after a 0.2 s gap
    assert estimator.counts["imu_gaps"] == 1 and estimator.estimate(t + 0.2) is None, "re-initialising"
    t = feed(estimator, q, stand_efforts(estimator, q, 2000.0), np.eye(3), 0.5, t0=t + 0.205)
    assert estimator.estimate(t).valid


def test_unloaded_feet_are_not_in_contact_and_no_contact_is_invalid(robot) -> None:
    estimator = BaseEstimator(EstimatorConfig(), robot)
    q = standing_q(robot)
    t = feed(estimator, q, stand_efforts(estimator, q, 2000.0), np.eye(3), 0.5)
    t = feed(estimator, q, stand_efforts(estimator, q, 100.0), np.eye(3), 0.1, t0=t)
    estimate = estimator.estimate(t)
    assert not estimate.in_contact.any() and not estimate.valid
    assert "no foot in contact" in estimate.problems


def test_contact_thresholds_follow_the_schedule_with_hysteresis() -> None:
    thresholds = ContactThresholds(stance_on=800.0, swing_on=1500.0, off_fraction=0.5)
    detector = ContactDetector(thresholds, n_feet=2)
    swing = np.array([False, True])  # leg 0 scheduled swing, leg 1 stance
    assert list(detector.update([1000.0, 1000.0], swing)) == [False, True], "early touchdown needs real load"
    assert list(detector.update([1600.0, 1000.0], swing)) == [True, True]
    assert list(detector.update([800.0, 450.0], swing)) == [True, True], "hysteresis: above half the threshold"
    assert list(detector.update([700.0, 350.0], swing)) == [False, False]
    assert list(detector.update([900.0, 900.0], None)) == [True, True], "no schedule: every leg a stance leg"
    with pytest.raises(ValueError, match="stance_on"):
        ContactThresholds(stance_on=2000.0, swing_on=1000.0).validate()
