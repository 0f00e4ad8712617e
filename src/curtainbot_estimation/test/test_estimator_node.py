"""The base_estimator node over real DDS on localhost: a probe publishes a standing machine's
IMU and joint states (the model's own kinematics, legs loaded), the node publishes base_state
and says on diagnostics when its estimate is valid and when it is not."""

from __future__ import annotations

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from ros_helpers import spin_until
from sensor_msgs.msg import Imu, JointState

from curtainbot_estimation.estimator_node import CONTACTS_PERIOD, INVALID_VARIANCE, EstimatorNode
from curtainbot_estimation.leg_odometry import LegOdometry
from curtainbot_model.config import default_config_path, load_robot_config
from curtainbot_msgs.msg import FootContacts

pytestmark = [pytest.mark.ros, pytest.mark.timeout(60)]


class Probe:
    def __init__(self, context) -> None:
        import rclpy

        self.robot = load_robot_config(default_config_path())
        self.node = rclpy.create_node("estimator_probe", context=context)
        self.estimator = EstimatorNode(context=context, parameter_overrides={"start_x": 2.0, "start_yaw": 0.5})
        self.executor = SingleThreadedExecutor(context=context)
        for node in (self.node, self.estimator):
            self.executor.add_node(node)
        self.odometry: list[Odometry] = []
        self.diagnostics: list[DiagnosticArray] = []
        self.node.create_subscription(Odometry, "base_state", self.odometry.append, 10)
        self.node.create_subscription(DiagnosticArray, "diagnostics", self.diagnostics.append, 10)
        self.contacts: list[FootContacts] = []
        self.node.create_subscription(FootContacts, "estimation/foot_contacts", self.contacts.append, 10)
        self.joint_states_sent = 0
        self.imu = self.node.create_publisher(Imu, "imu/data", 10)
        self.joints = self.node.create_publisher(JointState, "joint_states", 10)
        self.q = np.array([0.5 * (j.lower + j.upper) for j in self.robot.joints])
        legs = LegOdometry(self.robot)
        self.effort = np.zeros_like(self.q)
        for k, leg in enumerate(legs.legs):
            index = legs.joint_index[k]
            self.effort[index] = -leg.jacobian_in_base(self.q[index]).T @ np.array([0.0, 0.0, 2000.0])
        self.feet = legs.foot_positions(self.q)
        self.streaming = True
        self.joints_streaming = True
        self.node.create_timer(0.005, self.publish)

    def publish(self) -> None:
        if not self.streaming:
            return
        stamp = self.node.get_clock().now().to_msg()
        imu = Imu()
        imu.header.stamp, imu.header.frame_id = stamp, "imu_link"
        imu.linear_acceleration.z = 9.81
        imu.orientation_covariance[0] = -1.0
        self.imu.publish(imu)
        if not self.joints_streaming:
            return
        joints = JointState(name=list(self.robot.joint_names)[::-1])  # any order
        joints.header.stamp = stamp
        joints.position, joints.velocity = self.q[::-1].tolist(), [0.0] * len(self.q)
        joints.effort = self.effort[::-1].tolist()
        self.joints.publish(joints)
        self.joint_states_sent += 1

    def state(self) -> DiagnosticArray | None:
        for array in reversed(self.diagnostics):
            for status in array.status:
                if status.name == "base_estimator: state":
                    return status
        return None

    def close(self) -> None:
        self.executor.shutdown()
        self.estimator.destroy_node()
        self.node.destroy_node()


@pytest.fixture
def probe(ros_context):
    p = Probe(ros_context)
    yield p
    p.close()


def test_a_standing_machine_gets_a_valid_base_state_at_its_start_pose(probe) -> None:
    assert spin_until(probe.executor, lambda: (s := probe.state()) is not None and s.message == "valid", 10.0)
    assert spin_until(probe.executor, lambda: len(probe.odometry) > 20, 5.0)
    msg = probe.odometry[-1]
    assert (msg.header.frame_id, msg.child_frame_id) == ("odom", "base_link")
    p, o = msg.pose.pose.position, msg.pose.pose.orientation
    sinking = 2000.0 / probe.estimator.estimator.config.ground_stiffness  # each leg's load on config's ground
    height = np.mean(probe.estimator.estimator.legs.foot_radius - probe.feet[:, 2]) - sinking
    np.testing.assert_allclose([p.x, p.y, p.z], [2.0, 0.0, height], atol=1e-3)
    np.testing.assert_allclose([o.x, o.y, o.z, o.w], [0.0, 0.0, np.sin(0.25), np.cos(0.25)], atol=1e-4)
    covariance = np.array(msg.pose.covariance).reshape(6, 6)
    assert np.all(np.diag(covariance) >= 0.0) and np.all(np.diag(covariance) < 1e-2)


def test_the_feet_standing_are_published_at_each_change_of_contact(probe) -> None:
    assert spin_until(probe.executor, lambda: len(probe.contacts) >= 3, 10.0)
    last = probe.contacts[-1]
    assert list(last.in_contact) == [True] * 6
    np.testing.assert_allclose(last.load, 2000.0, rtol=1e-6)  # the vertical load the efforts were made of
    stamps = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in probe.contacts]
    assert np.all(np.diff(stamps) >= CONTACTS_PERIOD - 0.006)  # unchanged: at the period, not per joint state
    legs = LegOdometry(probe.robot)
    probe.effort[legs.joint_index[2]] = 0.0  # leg3 lifts off: its load is gone
    assert spin_until(probe.executor, lambda: not probe.contacts[-1].in_contact[2], 5.0)
    assert list(probe.contacts[-1].in_contact) == [True, True, False, True, True, True]
    assert probe.contacts[-1].load[2] == pytest.approx(0.0, abs=1e-6)
    assert len(probe.contacts) < probe.joint_states_sent / 5


def test_without_the_imu_the_state_is_invalid_and_says_why(probe) -> None:
    assert spin_until(probe.executor, lambda: (s := probe.state()) is not None and s.message == "valid", 10.0)
    probe.streaming = False
    assert spin_until(probe.executor, lambda: "no IMU sample" in probe.state().message, 5.0)
    assert probe.state().level == b"\x02"


def test_a_bad_joint_state_is_rejected_and_counted(probe) -> None:
    assert spin_until(probe.executor, lambda: (s := probe.state()) is not None and s.message == "valid", 10.0)
    bad = JointState(name=["leg1_coxa"], position=[0.0], velocity=[0.0], effort=[0.0])
    probe.joints.publish(bad)

    def counted() -> bool:
        values = {kv.key: kv.value for kv in probe.state().values}
        return int(values["rejected_messages"]) >= 1 and "1 names" in values["last_rejection"]

    assert spin_until(probe.executor, counted, 5.0)
    assert spin_until(probe.executor, lambda: probe.state().message == "valid", 5.0), "one bad message loses nothing"


def test_without_joint_states_the_published_state_is_marked_invalid(probe) -> None:
    assert spin_until(probe.executor, lambda: (s := probe.state()) is not None and s.message == "valid", 10.0)
    probe.joints_streaming = False
    assert spin_until(probe.executor, lambda: "no joint state" in probe.state().message, 5.0)
    count = len(probe.odometry)
    assert spin_until(probe.executor, lambda: len(probe.odometry) > count + 5, 5.0), "the IMU goes on"
    covariance = np.array(probe.odometry[-1].pose.covariance).reshape(6, 6)
    assert np.all(np.diag(covariance) >= INVALID_VARIANCE)
