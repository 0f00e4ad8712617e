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


def _tripod_walk_in_place(estimator: BaseEstimator, q0: np.ndarray, stiffness: float, cycles: int) -> float:
    """A base that stands still, level, while its load goes from one tripod to the other and each
    tripod lifts its feet 5 cm in turn, on ground that gives F / `stiffness` under a foot: the
    joint states of that motion (leg IK), the efforts of those loads. Returns the base's height."""
    legs, ramp, swing, total = estimator.legs, 60, 120, 6 * 2000.0  # ramp, swing: samples at 200 Hz
    nominal = legs.foot_positions(q0)  # in base_link
    height = float(np.mean(legs.foot_radius - nominal[:, 2])) - 2000.0 / stiffness
    tripods = (np.array([0, 2, 4]), np.array([1, 3, 5]))
    loads = np.full(6, 2000.0)
    t = 0.0

    def sample(loads: np.ndarray, lift: np.ndarray, stance: np.ndarray) -> None:
        nonlocal t
        feet = nominal.copy()
        feet[:, 2] = legs.foot_radius - loads / stiffness + lift - height  # centres in base_link
        q = q0.copy()
        effort = np.zeros_like(q0)
        for k, leg in enumerate(legs.legs):
            index = legs.joint_index[k]
            q[index] = leg.inverse_in_base(feet[k], check_limits=False)
            effort[index] = -leg.jacobian_in_base(q[index]).T @ np.array([0.0, 0.0, loads[k]])
        estimator.on_schedule(stance)
        estimator.on_imu(t, np.zeros(3), np.array([0.0, 0.0, G]))
        estimator.on_joints(t, q, np.zeros_like(q), effort)
        t += 0.005

    for _ in range(200):  # standing on six legs: the start-up
        sample(loads, np.zeros(6), np.ones(6, dtype=bool))
    for cycle in range(2 * cycles):
        carrying, lifting = tripods[cycle % 2], tripods[(cycle + 1) % 2]
        start = loads.copy()
        target = np.zeros(6)
        target[carrying] = total / 3
        for k in range(ramp):  # the load goes over to the carrying tripod
            loads = start + (target - start) * (k + 1) / ramp
            sample(loads, np.zeros(6), loads > 0.0)
        stance = np.zeros(6, dtype=bool)
        stance[carrying] = True
        for k in range(swing):
            lift = np.zeros(6)
            lift[lifting] = 0.05 * np.sin(np.pi * (k + 1) / swing)
            sample(loads, lift, stance)
    sample(loads, np.zeros(6), np.ones(6, dtype=bool))
    return height


def test_feet_sinking_under_their_load_do_not_lift_the_estimate(robot) -> None:
    """Each touchdown anchors a foot before it has taken its load; unmodelled, its sinking reads as
    the base rising at every step (seen in simulation: 0.4 mm/s while walking)."""
    stiffness = 6.0e5  # [N/m]: 6.7 mm under a tripod's 4 kN
    errors = {}
    for case, config in {
        "modelled": EstimatorConfig(ground_stiffness=stiffness),
        "unmodelled": EstimatorConfig(),
    }.items():
        estimator = BaseEstimator(config, robot)
        height = _tripod_walk_in_place(estimator, standing_q(robot), stiffness, cycles=4)
        estimate = estimator.estimate(estimator.last_imu)
        assert estimate.valid, estimate.problems
        errors[case] = estimate.position - np.array([0.0, 0.0, height])
    assert np.abs(errors["modelled"]).max() < 0.5e-3, errors
    assert errors["unmodelled"][2] > 2 * abs(errors["modelled"][2]) + 0.5e-3, errors  # what the model removes


def test_a_foot_is_measured_once_it_has_carried_its_load_for_the_settle_time(robot) -> None:
    config = EstimatorConfig(measure_load=1500.0, settle_time=0.1)
    estimator = BaseEstimator(config, robot)
    q = standing_q(robot)
    t = feed(estimator, q, stand_efforts(estimator, q, 2000.0), np.eye(3), 1.0)
    assert estimator.ekf.in_contact.all()
    light = stand_efforts(estimator, q, 2000.0)
    index = estimator.legs.joint_index[0]
    light[index] = stand_efforts(estimator, q, 1200.0)[index]  # in contact (> 800 N), not loaded enough
    t = feed(estimator, q, light, np.eye(3), 0.2, t0=t)
    assert estimator.contact.in_contact[0] and not estimator.ekf.in_contact[0]
    t = feed(estimator, q, stand_efforts(estimator, q, 2000.0), np.eye(3), 0.05, t0=t)
    assert not estimator.ekf.in_contact[0], "loaded for 0.05 s of the 0.1 s"
    feed(estimator, q, stand_efforts(estimator, q, 2000.0), np.eye(3), 0.1, t0=t)
    assert estimator.ekf.in_contact.all()


def test_a_fix_in_map_is_taken_through_odoms_pose_in_map_and_a_stale_one_is_not(robot) -> None:
    config = EstimatorConfig(map_from_odom=(10.0, 5.0, 0.5, np.pi / 2))
    estimator = BaseEstimator(config, robot)
    q = standing_q(robot)
    assert not estimator.on_fix(0.0, np.zeros(3)), "nothing before start-up"
    t = feed(estimator, q, stand_efforts(estimator, q, 2000.0), np.eye(3), 1.0)
    base = estimator.ekf.position.copy()
    prism_in_odom = base + np.array(config.prism) + np.array([0.001, 0.0, 0.0])  # 1 mm off in odom's x
    prism_in_map = np.array([10.0, 5.0, 0.5]) + pin.rpy.rpyToMatrix(0.0, 0.0, np.pi / 2) @ prism_in_odom
    for _ in range(20):
        assert estimator.on_fix(t - 0.1, prism_in_map)
    moved = estimator.ekf.position - base  # toward the fix along odom's x (map's y): the transform's direction
    assert moved[0] > 5e-5 and abs(moved[1]) < 0.1 * moved[0], moved  # a little: just after the start odom is exact
    assert not estimator.on_fix(t - 1.0, prism_in_map) and estimator.counts["stale_fixes"] == 1
    far = prism_in_map + np.array([0.0, 0.05, 0.0])
    assert not estimator.on_fix(t - 0.1, far) and estimator.counts["rejected_fixes"] == 1
