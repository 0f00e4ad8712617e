"""The estimator replayed over a recorded bag (written here with the bag writer: a machine
standing still, its IMU, joint states and truth), judged against the bag's truth."""

from __future__ import annotations

import math

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Imu, JointState

from curtainbot_bags.bag_reader import read_bag
from curtainbot_bags.bag_writer import BagWriter
from curtainbot_bringup.estimation_metrics import TRUTH, estimation_summary
from curtainbot_bringup.estimation_replay import ESTIMATE, IMU, JOINTS, main, replay, start_pose, unaided_summary
from curtainbot_estimation.estimation_config import load_estimation_config
from curtainbot_estimation.estimator_node import default_estimation_config_path
from curtainbot_estimation.leg_odometry import LegOdometry
from curtainbot_model.config import default_config_path, load_robot_config

pytestmark = pytest.mark.timeout(120)
LOAD = 2000.0  # [N] on each of the six feet
START = (1.5, -0.5, 0.4)  # x, y, heading of the truth


def _stamp(t: float) -> Time:
    return Time(sec=int(t), nanosec=round((t - int(t)) * 1e9))


def _standing_bag(path, truth_offset: np.ndarray) -> float:
    """4 s of a machine standing still; returns the base's true height."""
    robot = load_robot_config(default_config_path())
    config = load_estimation_config(default_estimation_config_path())
    legs = LegOdometry(robot)
    q = np.array([0.5 * (j.lower + j.upper) for j in robot.joints])
    effort = np.zeros_like(q)
    for k, leg in enumerate(legs.legs):
        index = legs.joint_index[k]
        effort[index] = -leg.jacobian_in_base(q[index]).T @ np.array([0.0, 0.0, LOAD])
    height = float(np.mean(legs.foot_radius - legs.foot_positions(q)[:, 2])) - LOAD / config.ground_stiffness
    x, y, yaw = START
    with BagWriter(path) as writer:
        for k in range(800):
            t = 10.0 + k * 0.005
            log = round(t * 1e9)
            imu = Imu()
            imu.header.stamp, imu.header.frame_id = _stamp(t), "imu_link"
            imu.linear_acceleration.z = 9.81
            writer.write(IMU, "sensor_msgs/msg/Imu", log, serialize_message(imu))
            joints = JointState(name=list(robot.joint_names), position=q.tolist(), effort=effort.tolist())
            joints.header.stamp, joints.velocity = _stamp(t), [0.0] * len(q)
            writer.write(JOINTS, "sensor_msgs/msg/JointState", log + 1000, serialize_message(joints))
            truth = Odometry()
            truth.header.stamp, truth.header.frame_id, truth.child_frame_id = _stamp(t), "odom", "base_link"
            p = np.array([x, y, height]) + (truth_offset if k else 0.0)  # the first sample: the start pose
            truth.pose.pose.position.x, truth.pose.pose.position.y, truth.pose.pose.position.z = p
            truth.pose.pose.orientation.z, truth.pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
            writer.write(TRUTH, "nav_msgs/msg/Odometry", log + 2000, serialize_message(truth))
    return height


def test_a_replayed_standing_machine_is_where_the_truth_says(tmp_path) -> None:
    _standing_bag(tmp_path / "bag", np.zeros(3))
    bag = read_bag(tmp_path / "bag", topics=(IMU, JOINTS, TRUTH))
    config = load_estimation_config(default_estimation_config_path())
    assert start_pose(bag[TRUTH]) == pytest.approx(START)
    estimates = replay(bag, config, load_robot_config(default_config_path()), start_pose(bag[TRUTH]))
    assert len(estimates) > 700  # one per IMU sample after the levelling's 0.2 s
    summary = estimation_summary({TRUTH: bag[TRUTH], ESTIMATE: estimates})
    assert summary["valid_fraction"] == 1.0
    assert summary["position_error_max"] < 2e-4 and summary["heading_error_max_deg"] < 1e-3
    unaided = unaided_summary(bag, load_robot_config(default_config_path()))  # no fixes in it: the same
    assert unaided["position_error_max"] == pytest.approx(summary["position_error_max"], abs=1e-9)


def test_an_offset_truth_shows_as_the_error_and_the_command_prints_it(tmp_path, capsys) -> None:
    _standing_bag(tmp_path / "bag", np.array([0.004, -0.003, 0.0]))
    assert main([str(tmp_path / "bag")]) == 0
    printed = capsys.readouterr().out
    summary = __import__("json").loads(printed)
    assert summary["position_error_final"] == pytest.approx(0.005, abs=2e-4)


def test_a_bag_without_the_sensors_is_refused(tmp_path, capsys) -> None:
    with BagWriter(tmp_path / "bag") as writer:
        writer.write(TRUTH, "nav_msgs/msg/Odometry", 1, serialize_message(Odometry()))
    assert main([str(tmp_path / "bag")]) == 2
    assert f"no {IMU} to replay" in capsys.readouterr().err
