"""The machine process's nodes over real DDS: the simulation owns the clock, publishes the
base state, the IMU and ground truth, waits for a lagging WBC but not for a dead one, leaves
the suction to the gripper, and injects a vacuum leak on request."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PoseArray, PoseStamped
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import String
from std_srvs.srv import SetBool

from curtainbot_model.model_report import standing_base_height
from curtainbot_msgs.msg import EndEffectorTarget, FootContacts, JointCommand
from curtainbot_sim.imu_model import ImuModel
from curtainbot_sim.sim_node import machine_nodes

pytestmark = [pytest.mark.ros, pytest.mark.timeout(90)]


@pytest.fixture
def machine_process():
    """The driver and the simulation on one executor in a thread, with use_sim_time, as `machine` runs them."""
    context = Context()
    rclpy.init(context=context, args=["--ros-args", "-p", "use_sim_time:=true"])
    driver, simulation = machine_nodes(context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(driver)
    executor.add_node(simulation)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    try:
        yield context, driver, simulation
    finally:
        executor.shutdown(timeout_sec=2.0)
        thread.join(timeout=5.0)
        driver.hold_and_close()
        simulation.destroy_node()
        driver.destroy_node()
        rclpy.shutdown(context=context)


class Probe:
    def __init__(self, context) -> None:
        self.node = Node("probe", context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.last: dict[str, object] = {}
        self.counts: dict[str, int] = {}
        for topic, kind in (
            ("/clock", Clock),
            ("base_state", Odometry),
            ("joint_states", JointState),
            ("sim/ee_pose", PoseStamped),
            ("sim/panel_pose", PoseStamped),
            ("sim/foot_positions", PoseArray),
            ("sim/foot_contacts", FootContacts),
        ):
            self.node.create_subscription(kind, topic, lambda msg, t=topic: self._store(t, msg), 10)

    def _store(self, topic: str, msg) -> None:
        self.last[topic] = msg
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def clock(self) -> float:
        msg = self.last.get("/clock")
        return -1.0 if msg is None else msg.clock.sec + 1e-9 * msg.clock.nanosec

    def spin_until(self, condition, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)
            if condition():
                return True
        return False

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()


def test_clock_base_state_and_ground_truth(robot, machine_process) -> None:
    context, _, _ = machine_process
    probe = Probe(context)
    try:
        assert probe.spin_until(lambda: probe.clock() > 0.5 and "joint_states" in probe.last, 30.0)
        base = probe.last["base_state"]
        assert base.header.frame_id == "odom" and base.child_frame_id == "base_link"
        assert base.pose.pose.position.z == pytest.approx(standing_base_height(robot), abs=0.01)
        assert len(probe.last["sim/foot_positions"].poses) == 6
        contacts = probe.last["sim/foot_contacts"]  # standing on six feet, which carry the robot's weight
        assert list(contacts.in_contact) == [True] * 6
        assert sum(contacts.load) == pytest.approx(robot.total_mass() * 9.81, rel=0.05)
        assert probe.counts["base_state"] > 3 * probe.counts["sim/ee_pose"]  # 500 Hz against 100 Hz
        joints = probe.last["joint_states"]  # the driver, from the simulated controller's CAN feedback
        assert list(joints.name) == list(robot.joint_names)
        stamp = joints.header.stamp.sec + 1e-9 * joints.header.stamp.nanosec
        assert 0.0 < stamp <= probe.clock() + 1e-9  # on the simulation's clock
    finally:
        probe.close()


def test_imu_data_at_the_imu_rate_in_sim_time(sim_config, machine_process) -> None:
    """imu/data: one sample per IMU period of sim time, stamped on the physics grid, frame
    imu_link, covariances of the configured white noise, orientation unknown."""
    context, _, simulation = machine_process
    probe = Probe(context)
    received: list[Imu] = []
    qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
    probe.node.create_subscription(Imu, "imu/data", received.append, qos)
    period_ns = round(1e9 / sim_config.imu.rate)
    try:
        assert probe.spin_until(lambda: probe.clock() > 0.2 and received, 30.0)
        start = len(received)
        assert probe.spin_until(lambda: len(received) >= start + 100, 60.0)  # 0.5 s of sim time
        stamps = [m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec for m in received]
        assert all(stamp % period_ns == 0 for stamp in stamps)  # on the IMU's grid of sim time
        gaps = np.diff(stamps)
        assert gaps.min() == period_ns  # never faster than the rate, never twice a sample
        # Every sample of the span arrived (a slow probe may lose a few over DDS: not more than 10 %).
        assert len(stamps) >= 0.9 * ((stamps[-1] - stamps[0]) // period_ns + 1)
        assert stamps[-1] <= probe.clock() * 1e9 + 1.0  # a sample is never ahead of /clock
        msg = received[-1]
        assert msg.header.frame_id == "imu_link"
        assert msg.orientation_covariance[0] == -1.0
        gyro_variance, accel_variance = ImuModel(sim_config.imu).variances()
        for covariance, variance in (
            (msg.angular_velocity_covariance, gyro_variance),
            (msg.linear_acceleration_covariance, accel_variance),
        ):
            assert np.asarray(covariance).reshape(3, 3) == pytest.approx(np.diag([variance] * 3), rel=1e-12)
            assert variance > 0.0
        # Standing: gravity's reaction along the IMU's up axis, the gyro near 0 (noise and bias).
        accel = [msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z]
        assert accel == pytest.approx([0.0, 0.0, 9.81], abs=1.0)  # the trunk still rocks on its contacts
        assert abs(msg.angular_velocity.z) < 0.05
        assert simulation.imu_pub.get_subscription_count() >= 1
    finally:
        probe.close()


def test_physics_waits_for_a_silent_wbc_gives_up_and_resumes(robot, machine_process) -> None:
    context, _, simulation = machine_process
    probe = Probe(context)
    publisher = probe.node.create_publisher(JointCommand, "joint_commands", 10)
    command = JointCommand(name=list(robot.joint_names))
    gate = simulation.gates["joint_commands"]
    gate.timeout = 10.0  # the stall checks below need the gate not to give up on a loaded machine
    try:
        assert probe.spin_until(lambda: probe.clock() > 0.2, 30.0)
        command.header.stamp = probe.last["/clock"].clock
        publisher.publish(command)  # the driver rejects it (no values); the simulation sees its stamp
        assert probe.spin_until(lambda: simulation.waits > 0, 10.0)
        stamped = probe.clock()
        probe.spin_until(lambda: False, 0.5)
        stalled = probe.clock()
        assert stalled <= stamped + simulation.max_command_lag + simulation.period + 0.05
        assert not gate.given_up

        # The WBC stays silent: after lockstep_timeout of wall clock the physics runs on.
        gate.timeout = simulation.lockstep_timeout
        assert probe.spin_until(lambda: probe.clock() > stalled + 0.3, 30.0)
        assert gate.given_up

        # A restarted WBC (a new publisher): lockstep again, each command releases the next tick.
        probe.node.destroy_publisher(publisher)
        publisher = probe.node.create_publisher(JointCommand, "joint_commands", 10)

        def answer() -> bool:
            command.header.stamp = probe.last["/clock"].clock
            publisher.publish(command)
            return not gate.given_up

        assert probe.spin_until(answer, 10.0)
        gate.timeout = 10.0
        command.header.stamp = probe.last["/clock"].clock
        publisher.publish(command)
        stamped = command.header.stamp.sec + 1e-9 * command.header.stamp.nanosec
        probe.spin_until(lambda: False, 0.5)
        assert probe.clock() <= stamped + simulation.max_command_lag + simulation.period + 0.05
    finally:
        probe.close()


def test_the_planners_suction_flag_switches_nothing_and_a_vacuum_leak_is_injected(machine_process) -> None:
    context, _, simulation = machine_process
    probe = Probe(context)
    publisher = probe.node.create_publisher(EndEffectorTarget, "end_effector_target", 10)
    holders: list[str] = []
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    probe.node.create_subscription(String, "sim/panel_holders", lambda msg: holders.append(msg.data), latched)
    client = probe.node.create_client(SetBool, "sim/vacuum_leak")
    try:
        assert probe.spin_until(lambda: probe.clock() > 0.1 and holders, 30.0)
        assert holders == ["rack"]
        target = EndEffectorTarget(suction_on=True, payload_mass=100.0, phase="pick")
        for _ in range(20):
            target.header.stamp = probe.last["/clock"].clock
            publisher.publish(target)
            probe.spin_until(lambda: False, 0.02)
        assert not simulation.machine.suction and holders == ["rack"]  # only PC_Gripper switches the valve
        assert client.wait_for_service(timeout_sec=10.0)
        future = client.call_async(SetBool.Request(data=True))
        assert probe.spin_until(future.done, 10.0)
        assert future.result().success and simulation.machine.controller.faults.vacuum_leak
    finally:
        probe.close()
