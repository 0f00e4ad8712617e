"""The wbc node over real DDS on localhost: commands at its rate from valid inputs, hold
with a reported reason (and mode) on stale, future, non-finite or implausible inputs,
recovery, and it keeps running."""

from __future__ import annotations

import copy
import functools
import math
import time

import numpy as np
import pinocchio as pin
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from curtainbot_msgs.msg import EndEffectorTarget, FootTarget, JointCommand, SwingFootTargets, TrunkTarget, WbcStatus
from curtainbot_wbc.wbc_node import WbcNode

RATE = 100.0  # [Hz] lighter than the 500 Hz default on a shared 2-core machine


def _pose(msg, placement) -> None:
    msg.position.x, msg.position.y, msg.position.z = (float(v) for v in placement.translation)
    q = pin.Quaternion(placement.rotation)
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = q.x, q.y, q.z, q.w


class InputPublisher:
    """Publishes a standing robot's state and at-rest targets, stamped now."""

    def __init__(self, node, controller, state, targets, joint_names) -> None:
        self.node, self.state, self.joint_names = node, state, joint_names
        self.publishers = {
            "joint_states": node.create_publisher(JointState, "joint_states", 1),
            "base_state": node.create_publisher(Odometry, "base_state", 1),
            "trunk_target": node.create_publisher(TrunkTarget, "trunk_target", 1),
            "end_effector_target": node.create_publisher(EndEffectorTarget, "end_effector_target", 1),
            "swing_foot_targets": node.create_publisher(SwingFootTargets, "swing_foot_targets", 1),
        }
        dyn = controller.dynamics
        self.trunk, self.ee = TrunkTarget(), EndEffectorTarget()
        self.trunk.header.frame_id = self.ee.header.frame_id = "odom"
        _pose(self.trunk.pose, dyn.frame_placement(dyn.base_frame))
        _pose(self.ee.pose, dyn.frame_placement(dyn.ee_frame))
        self.feet = SwingFootTargets()
        self.feet.header.frame_id = "odom"
        self.feet.feet = []
        for i, foot in enumerate(targets.feet):
            entry = FootTarget(leg_name=f"leg{i + 1}", in_contact=True)
            entry.position.x, entry.position.y, entry.position.z = (float(v) for v in foot.position)
            self.feet.feet.append(entry)
        self.joint_velocity = [0.0] * len(joint_names)
        self.stamp_offset: dict[str, float] = {}  # [s] added to a topic's stamp

    def publish(self, topics=None) -> None:
        now = self.node.get_clock().now()
        joints = JointState(
            name=list(self.joint_names),
            position=self.state.joint_positions.tolist(),
            velocity=list(self.joint_velocity),
        )
        base = Odometry()
        base.header.frame_id, base.child_frame_id = "odom", "base_link"
        base.pose.pose.position.z = float(self.state.base_position[2])
        base.pose.pose.orientation.w = 1.0
        messages = {
            "joint_states": joints,
            "base_state": base,
            "trunk_target": self.trunk,
            "end_effector_target": self.ee,
            "swing_foot_targets": self.feet,
        }
        for topic, msg in messages.items():
            if topics is None or topic in topics:
                offset = Duration(nanoseconds=round(1e9 * self.stamp_offset.get(topic, 0.0)))
                msg.header.stamp = (now + offset).to_msg()
                self.publishers[topic].publish(msg)


@pytest.fixture
def graph(make_controller, standing_state, rest_targets, robot):
    context = Context()
    rclpy.init(context=context)
    executor = SingleThreadedExecutor(context=context)
    wbc = WbcNode(
        context=context, parameter_overrides=[Parameter("rate", value=RATE), Parameter("stale_timeout", value=0.2)]
    )
    driver = rclpy.create_node("test_driver", context=context)
    executor.add_node(wbc)
    executor.add_node(driver)
    controller = make_controller()
    inputs = InputPublisher(
        driver, controller, standing_state, rest_targets(controller, standing_state), robot.joint_names
    )
    received = {"commands": [], "status": [], "diagnostics": []}
    driver.create_subscription(JointCommand, "joint_commands", received["commands"].append, 10)
    driver.create_subscription(WbcStatus, "wbc_status", received["status"].append, 10)
    driver.create_subscription(DiagnosticArray, "diagnostics", received["diagnostics"].append, 10)
    try:
        yield executor, inputs, received, robot
    finally:
        executor.shutdown()
        wbc.destroy_node()
        driver.destroy_node()
        rclpy.shutdown(context=context)


def _run(executor, inputs, seconds: float, topics=None, every: float = 0.02) -> None:
    deadline = time.monotonic() + seconds
    next_publish = 0.0
    while time.monotonic() < deadline:
        if time.monotonic() >= next_publish:
            inputs.publish(topics)
            next_publish = time.monotonic() + every
        executor.spin_once(timeout_sec=0.005)


@pytest.mark.timeout(60)
def test_commands_from_valid_inputs_then_hold_on_stale_then_recover(graph) -> None:
    executor, inputs, received, robot = graph
    _run(executor, inputs, 1.5)
    good = [s for s in received["status"] if not s.fallback_active]
    assert len(good) >= 20, [s.fallback_reason for s in received["status"][-3:]]
    status, command = good[-1], received["commands"][-1]
    assert list(command.name) == list(robot.joint_names)
    assert all(math.isfinite(v) for v in command.position + command.effort)
    weight = robot.total_mass() * robot.gravity
    assert sum(f.force.z for f in status.contact_forces) == pytest.approx(weight, rel=5e-3)
    assert [level.priority for level in status.levels] == [2, 3, 4]
    assert {e.name for e in status.task_errors} >= {"end_effector", "trunk", "posture"}
    assert status.support_margin > 0.5
    # The state stops: after the stale timeout the node holds and says why.
    count = len(received["status"])
    _run(executor, inputs, 0.8, topics={"trunk_target", "end_effector_target", "swing_foot_targets"})
    stale = received["status"][count:]
    assert stale and stale[-1].fallback_active and "stale" in stale[-1].fallback_reason
    held = received["commands"][-1]
    np.testing.assert_allclose(held.position, command.position, atol=1e-3)
    assert all(v == 0.0 for v in held.velocity)
    assert any(d.status and d.status[0].level == DiagnosticStatus.WARN for d in received["diagnostics"])
    # Fresh state again: control resumes.
    count = len(received["status"])
    _run(executor, inputs, 0.8)
    assert not received["status"][-1].fallback_active
    assert received["status"][-1].mode == WbcStatus.MODE_CONTROLLING


def _run_until(executor, inputs, condition, timeout: float = 10.0, every: float = 0.02) -> bool:
    """Publish the inputs every `every` s and spin until `condition()` holds (False at timeout)."""
    deadline = time.monotonic() + timeout
    next_publish = 0.0
    while time.monotonic() < deadline:
        if condition():
            return True
        if time.monotonic() >= next_publish:
            inputs.publish()
            next_publish = time.monotonic() + every
        executor.spin_once(timeout_sec=0.005)
    return condition()


def _ahead(stamp_offset):
    return lambda inputs: inputs.stamp_offset.update(stamp_offset)


def _swing_up(inputs):
    foot = inputs.feet.feet[1]
    foot.in_contact = False
    foot.position.z += 0.5


# (change to the inputs, the limit the node must name); each is undone by a fresh InputPublisher state.
IMPLAUSIBLE = [
    (lambda i: setattr(i.ee.pose.position, "x", i.ee.pose.position.x + 0.5), "end_effector_position"),
    (lambda i: setattr(i.trunk.pose.position, "z", -0.3), "trunk_height"),
    (lambda i: setattr(i.trunk.twist.linear, "x", 1e3), "trunk_linear_velocity"),
    (lambda i: setattr(i.ee.accel.angular, "z", 50.0), "end_effector_angular_acceleration"),
    (_swing_up, "swing_foot_position"),
    (lambda i: setattr(i.feet.header, "frame_id", "map"), "frame_id"),
    (_ahead({"trunk_target": 1000.0}), "max_future_stamp"),
    (_ahead({"joint_states": -0.5}), "stale_timeout"),
]


@pytest.mark.timeout(120)
def test_implausible_inputs_hold_naming_the_limit_and_recover(graph) -> None:
    """Each kind of limit over DDS: the node holds (MODE_HOLDING, the limit in the reason and
    the diagnostic), commands stay the last good posture, and it controls again after."""
    executor, inputs, received, _ = graph
    status, diagnostics = received["status"], received["diagnostics"]

    def controlling() -> bool:
        return bool(status) and status[-1].mode == WbcStatus.MODE_CONTROLLING

    def held(limit: str) -> bool:
        return status[-1].mode == WbcStatus.MODE_HOLDING and limit in status[-1].fallback_reason

    def named(limit: str) -> bool:
        values = [k for d in diagnostics[-2:] for k in d.status[0].values]
        return any(k.key == "rejected_limit" and k.value == limit for k in values)

    assert _run_until(executor, inputs, controlling)
    for change, limit in IMPLAUSIBLE:
        saved = (copy.deepcopy(inputs.trunk), copy.deepcopy(inputs.ee), copy.deepcopy(inputs.feet))
        change(inputs)
        assert _run_until(executor, inputs, functools.partial(held, limit)), (limit, status[-1].fallback_reason)
        assert status[-1].fallback_active and all(v == 0.0 for v in received["commands"][-1].velocity)
        assert _run_until(executor, inputs, functools.partial(named, limit)), limit
        inputs.trunk, inputs.ee, inputs.feet = saved
        inputs.stamp_offset.clear()
        assert _run_until(executor, inputs, controlling), (limit, status[-1].fallback_reason)


@pytest.mark.timeout(60)
def test_non_finite_state_is_rejected_and_the_node_keeps_running(graph) -> None:
    executor, inputs, received, _ = graph
    _run(executor, inputs, 0.8)
    inputs.joint_velocity = [float("nan")] * len(inputs.joint_names)
    _run(executor, inputs, 0.5)
    assert received["status"][-1].fallback_active and "non-finite" in received["status"][-1].fallback_reason
    assert all(math.isfinite(v) for v in received["commands"][-1].position)
    inputs.joint_velocity = [0.0] * len(inputs.joint_names)
    _run(executor, inputs, 0.5)
    assert not received["status"][-1].fallback_active


@pytest.mark.timeout(60)
def test_sim_time_drives_the_control_rate(make_controller, standing_state, rest_targets, robot) -> None:
    """With use_sim_time the node cycles on /clock: no clock, no cycles; 0.5 s of sim time,
    about 0.5 s x rate cycles, however fast the clock is published."""
    from rosgraph_msgs.msg import Clock

    context = Context()
    rclpy.init(context=context)
    executor = SingleThreadedExecutor(context=context)
    wbc = WbcNode(
        context=context,
        parameter_overrides=[
            Parameter("rate", value=RATE),
            Parameter("stale_timeout", value=0.2),
            Parameter("use_sim_time", value=True),
        ],
    )
    sim = rclpy.create_node("test_sim", context=context, parameter_overrides=[Parameter("use_sim_time", value=True)])
    executor.add_node(wbc)
    executor.add_node(sim)
    try:
        clock_publisher = sim.create_publisher(Clock, "/clock", 10)
        controller = make_controller()
        inputs = InputPublisher(
            sim, controller, standing_state, rest_targets(controller, standing_state), robot.joint_names
        )
        commands: list = []
        sim.create_subscription(JointCommand, "joint_commands", commands.append, 100)
        deadline = time.monotonic() + 0.5
        while time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.01)
        assert commands == []  # no /clock yet: sim time stands still
        for step in range(1, 51):  # 0.5 s of sim time in 10 ms steps, as fast as it goes
            message = Clock()
            message.clock.sec, message.clock.nanosec = divmod(step * 10_000_000, 1_000_000_000)
            clock_publisher.publish(message)
            for _ in range(5):
                executor.spin_once(timeout_sec=0.002)
            inputs.publish()
            for _ in range(5):
                executor.spin_once(timeout_sec=0.002)
        end = time.monotonic() + 0.3
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)
        assert 30 <= len(commands) <= 55
        assert commands[-1].header.stamp.sec * 1e9 + commands[-1].header.stamp.nanosec <= 0.5e9 + 1
    finally:
        executor.shutdown()
        wbc.destroy_node()
        sim.destroy_node()
        rclpy.shutdown(context=context)


def test_one_episode_per_mode_and_broken_limit(make_controller, standing_state, rest_targets) -> None:
    """The WARN is logged when the episode key changes: the same limit with another value is
    the same episode, another limit or mode a new one, controlling none."""
    from curtainbot_wbc.wbc_node import episode_key

    controller = make_controller()
    keys = []
    for offset, twist in ((0.0, 0.0), (0.5, 0.0), (0.7, 0.0), (0.0, 1e3)):
        targets = rest_targets(controller, standing_state)
        targets.end_effector.position = targets.end_effector.position + np.array([offset, 0.0, 0.0])
        targets.trunk.linear_velocity = np.array([twist, 0.0, 0.0])
        keys.append(episode_key(controller.step(standing_state, targets)))
    stale = episode_key(controller.hold(standing_state, "no trunk_target received yet"))
    assert keys[0] == () and keys[1] == keys[2] != keys[3] and stale not in keys
    assert keys[1][1:] == ("end_effector_target", "end_effector_position")
    assert keys[3][1:] == ("trunk_target", "trunk_linear_velocity")
