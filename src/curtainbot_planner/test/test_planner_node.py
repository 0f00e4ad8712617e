"""The planner node over real DDS on localhost: accept, feedback, result, reject with the
reason, one goal at a time, cancel with a smooth stop (also while planning), hold without
state, pause and abort when the machine stops following, the gripper and the release gate.

A stand-in for the WBC and the machine echoes the planned trunk pose on base_state and the
arm joints that realize end_effector_target (the planner's own arm IK) on joint_states, with
the arm's static efforts for the mass it carries; it publishes driver_status (ENABLED,
active, the gripper) and wbc_status (CONTROLLING) and serves the driver's `suction` service.
Its mount takes the panel's load as the WBC's payload ramps down in `transfer` (mount=False:
no mount, the arm keeps carrying the panel while the suction is on).
"""

from __future__ import annotations

import math
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import yaml
from action_msgs.msg import GoalStatus
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from process_helpers import stop_process
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool

from curtainbot_msgs.action import InstallPanel, TurnInPlace, WalkTo
from curtainbot_msgs.msg import DriverStatus, EndEffectorTarget, TrunkTarget, WbcStatus
from curtainbot_planner.conversions import pose_from_message, pose_message
from curtainbot_planner.planner_config import planner_config_from_dict, unflatten_parameters
from curtainbot_planner.rotations import angle_between, rotation_from_rpy
from curtainbot_planner.whole_body_model import WholeBodyModel

pytestmark = [pytest.mark.ros, pytest.mark.timeout(120)]

FAST = {  # a quicker gait and shorter phases, so that each goal takes seconds
    "gait.cycle_time": 2.0,
    "trunk.ramp_time": 1.0,
    "trunk.posture_time": 1.0,
    "stop_time": 1.0,
    "state_timeout": 4.0,  # two cores shared with other test runs: allow the echo to lag
    "health.status_timeout": 2.0,  # the same for the stand-in's status topics
    "health.abort_timeout": 2.0,
    **{
        f"task.phases.{name}.duration": 1.0
        for name in ("pick", "lift", "approach", "adjust", "align", "transfer", "release", "retract")  # dock: 5 s
    },
}


STARTUP = 30.0  # [s] the planner process's start (imports, model, seed table) on a loaded 2-core machine


class Machine:
    """Echoes the targets as the measured state (a perfect WBC on a perfect machine)."""

    def __init__(self, node, model, echo: bool = True) -> None:
        self.node, self.model, self.echo = node, model, echo
        self.trunk_targets: list[tuple[float, TrunkTarget]] = []
        self.ee_targets: list[EndEffectorTarget] = []
        self.diagnostics: list[str] = []
        self.arm_q = model.carry_joint_positions.copy()
        self.trunk = None
        self.wbc_mode = WbcStatus.MODE_CONTROLLING
        self.mount = True  # the mount takes the load that the WBC's payload no longer models
        self.suction = False
        self.suction_calls: list[bool] = []
        self.panel_mass = 0.0
        self.payload = 0.0  # [kg] the latest ee target's payload model
        self.base_publisher = node.create_publisher(Odometry, "base_state", 10)
        self.joint_publisher = node.create_publisher(JointState, "joint_states", 10)
        self.driver_publisher = node.create_publisher(DriverStatus, "driver_status", 1)
        self.wbc_publisher = node.create_publisher(WbcStatus, "wbc_status", 10)
        node.create_service(SetBool, "suction", self.suction_callback)
        node.create_subscription(TrunkTarget, "trunk_target", self.trunk_callback, 10)
        node.create_subscription(EndEffectorTarget, "end_effector_target", self.ee_callback, 10)
        node.create_subscription(DiagnosticArray, "diagnostics", self.diagnostics_callback, 10)
        node.create_timer(0.02, self.publish_state)
        # the status topics from a thread of their own: the executor busy with the echo's IK
        # on a loaded machine must not make the machine look stopped (a pause of the plan)
        self.running = True
        self.status_thread = threading.Thread(target=self.publish_status_loop, daemon=True)
        self.status_thread.start()

    def trunk_callback(self, message: TrunkTarget) -> None:
        self.trunk_targets.append((time.monotonic(), message))
        self.trunk = pose_from_message(message.pose)

    def ee_callback(self, message: EndEffectorTarget) -> None:
        if self.trunk is None:
            return
        self.ee_targets.append(message)
        self.payload = message.payload_mass
        self.panel_mass = max(self.panel_mass, message.payload_mass)
        position, rotation = pose_from_message(message.pose)  # same sample as the trunk target just before
        result = self.model.solve_arm_ik(
            *self.trunk, position, rotation, self.arm_q, iterations=20, seed_fallback=False
        )
        self.arm_q = result.joint_positions

    def diagnostics_callback(self, message: DiagnosticArray) -> None:
        self.diagnostics += [status.message for status in message.status]

    def suction_callback(self, request, response):
        self.suction_calls.append(bool(request.data))
        self.suction = bool(request.data)
        response.success = True
        return response

    def carried_mass(self) -> float:
        """What the arm carries: the panel while the suction holds it, less what the mount
        took (the WBC's payload model going down in transfer)."""
        if not self.suction:
            return 0.0
        return self.payload if self.mount else self.panel_mass

    def publish_status_loop(self) -> None:
        while self.running:
            self.publish_status()
            time.sleep(0.02)

    def stop(self) -> None:
        self.running = False
        self.status_thread.join(timeout=5.0)

    def publish_status(self) -> None:
        stamp = self.node.get_clock().now().to_msg()
        status = DriverStatus(state=DriverStatus.STATE_ENABLED, active=True)
        status.header.stamp = stamp
        status.gripper.suction_commanded = status.gripper.suction_on = self.suction
        status.gripper.holding = status.gripper.panel_present = self.suction
        status.gripper.vacuum = 60000.0 if self.suction else 0.0
        self.driver_publisher.publish(status)
        wbc = WbcStatus(mode=self.wbc_mode, support_margin=0.3)
        wbc.header.stamp = stamp
        self.wbc_publisher.publish(wbc)

    def publish_state(self) -> None:
        if not self.echo:
            return
        stamp = self.node.get_clock().now().to_msg()
        position, rotation = self.trunk if self.trunk is not None else (np.array([0.0, 0.0, 0.84]), np.eye(3))
        odometry = Odometry()
        odometry.header.stamp, odometry.header.frame_id, odometry.child_frame_id = stamp, "odom", "base_link"
        odometry.pose.pose = pose_message(position, rotation)
        self.base_publisher.publish(odometry)
        joints = JointState()
        joints.header.stamp = stamp
        joints.name = list(self.model.arm_joint_names)
        joints.position = [float(x) for x in self.arm_q]
        bare = self.model.arm_gravity_torques(rotation, self.arm_q, 0.0)
        per_kg = self.model.arm_gravity_torques(rotation, self.arm_q, 1.0) - bare  # gravity is affine in the mass
        joints.effort = [float(x) for x in bare + self.carried_mass() * per_kg]
        self.joint_publisher.publish(joints)


@pytest.fixture
def graph(ros_context, request, robot, tmp_path):
    """The planner in a process of its own (as deployed), the machine and operator here."""
    import rclpy

    echo = getattr(request, "param", True)
    parameters = tmp_path / "planner.yaml"
    parameters.write_text(yaml.safe_dump({"planner": {"ros__parameters": unflatten_parameters(FAST)}}))
    process = subprocess.Popen(
        [sys.executable, "-m", "curtainbot_planner.planner_node", "--ros-args", "--params-file", str(parameters)],
        stdout=subprocess.DEVNULL,
        stderr=None,
    )
    config = planner_config_from_dict(unflatten_parameters(FAST))
    helper = rclpy.create_node("machine_and_operator", context=ros_context)
    machine = Machine(helper, WholeBodyModel(robot, config.arm), echo)
    machine.process = process
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(helper)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    try:
        yield config, helper, machine
    finally:
        machine.stop()
        stop_process(process, timeout=10.0, kill_timeout=5.0)
        executor.shutdown(timeout_sec=5.0)
        thread.join(timeout=5.0)
        helper.destroy_node()


def wait_for(condition, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while not condition() and time.monotonic() < deadline:
        time.sleep(0.02)
    return condition()


def send(helper, action_type, name: str, goal, feedback: list):
    client = ActionClient(helper, action_type, name)
    assert client.wait_for_server(timeout_sec=10.0)
    future = client.send_goal_async(goal, feedback_callback=lambda message: feedback.append(message.feedback))
    assert wait_for(future.done, 20.0), "no goal response"
    return client, future.result()


def result_of(handle, timeout: float):
    future = handle.get_result_async()
    assert wait_for(future.done, timeout), "no result"
    return future.result()


REFERENCE_SPACING = 0.03  # [s] messages this close are judged by their gap as it is
MAX_SPACING = 0.1  # [s] messages further apart (a stalled process) are not judged


def velocity_step(targets: list[tuple[float, TrunkTarget]]) -> float:
    """Largest step of the trunk velocity target between consecutive messages beyond what
    their stamped acceleration feed-forward explains [m/s, rad/s] (zero for a C1 stream,
    whatever the publishing jitter).

    The trapezoid rule's own error grows as dt^3 (dt^3 / 12 times the snap), so the gap of
    messages further apart than REFERENCE_SPACING is scaled by (REFERENCE_SPACING / dt)^3: a
    smooth stream stays small at any spacing, a velocity step of 0.1 m/s still shows at
    MAX_SPACING (a loaded 2-core machine's 100 Hz timer delivered only 26 of its pairs within
    30 ms). Enough pairs for the check to mean something (not a rate bound).
    """
    messages = [m for _, m in targets]
    t = np.array([m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in messages])
    v = np.array([[m.twist.linear.x, m.twist.linear.y, m.twist.angular.z] for m in messages])
    a = np.array([[m.accel.linear.x, m.accel.linear.y, m.accel.angular.z] for m in messages])
    if len(t) < 2:
        return 0.0
    dt = np.diff(t)
    gap = np.abs(np.diff(v, axis=0) - dt[:, None] * (a[1:] + a[:-1]) / 2.0).max(axis=1)
    judged = (dt > 0.0) & (dt < MAX_SPACING)
    assert judged.sum() >= 50, f"only {judged.sum()} pairs of targets within {MAX_SPACING} s to judge the stream by"
    scale = np.minimum(1.0, (REFERENCE_SPACING / dt[judged]) ** 3)
    return float((gap[judged] * scale).max())


def test_turn_in_place_is_accepted_reports_feedback_and_succeeds(graph) -> None:
    config, helper, machine = graph
    assert wait_for(lambda: len(machine.trunk_targets) > 20, STARTUP), "the planner does not hold the measured pose"
    feedback: list = []
    _, handle = send(helper, TurnInPlace, "turn_in_place", TurnInPlace.Goal(angle=0.3), feedback)
    assert handle.accepted
    response = result_of(handle, 40.0)
    assert response.status == GoalStatus.STATUS_SUCCEEDED, response.result.message
    assert response.result.success and response.result.message == ""
    assert abs(response.result.heading_error) < math.radians(1.0)
    assert response.result.base_drift < 0.01
    assert feedback and 0.0 < max(f.progress for f in feedback) <= 1.0
    assert max(f.turned_angle for f in feedback) == pytest.approx(0.3, abs=0.02)
    assert all(f.stability_margin >= config.stability.margin for f in feedback)
    assert velocity_step(machine.trunk_targets) < 1e-3  # a smooth stream: no step in the targets


def test_an_unreachable_panel_is_rejected_with_the_reason(graph) -> None:
    _, helper, machine = graph
    assert wait_for(lambda: len(machine.trunk_targets) > 20, STARTUP)
    goal = InstallPanel.Goal(task_type=InstallPanel.Goal.TASK_WALL, panel_mass=100.0)
    goal.panel_target.header.frame_id = "odom"
    goal.panel_target.pose = pose_message(np.array([4.5, 0.0, 1.6]), np.eye(3))
    _, handle = send(helper, InstallPanel, "install_panel", goal, [])
    response = result_of(handle, 30.0)  # planned while holding, refused before anything moves
    assert response.status == GoalStatus.STATUS_ABORTED
    assert not response.result.success
    assert "rejected" in response.result.message and "outside the arm's workspace" in response.result.message
    assert wait_for(lambda: any("rejected" in m and "workspace" in m for m in machine.diagnostics), 20.0)
    positions = np.array([[m.pose.position.x, m.pose.position.y] for _, m in machine.trunk_targets])
    assert np.abs(positions - positions[0]).max() < 1e-9  # the robot held still


def test_one_goal_at_a_time_and_cancel_stops_smoothly(graph) -> None:
    _, helper, machine = graph
    assert wait_for(lambda: len(machine.trunk_targets) > 20, STARTUP)
    goal = WalkTo.Goal()
    goal.goal.header.frame_id = "odom"
    goal.goal.pose = pose_message(np.array([1.5, 0.0, 0.84]), np.eye(3))
    feedback: list = []
    _, handle = send(helper, WalkTo, "walk_to", goal, feedback)
    assert handle.accepted
    assert wait_for(lambda: len(feedback) > 15, 60.0)  # walking for a while (planning first: seconds under load)
    _, second = send(helper, TurnInPlace, "turn_in_place", TurnInPlace.Goal(angle=0.2), [])
    assert not second.accepted
    assert wait_for(lambda: any("another motion goal" in m for m in machine.diagnostics), 20.0)
    moving = np.hypot(machine.trunk_targets[-1][1].twist.linear.x, machine.trunk_targets[-1][1].twist.linear.y)
    assert moving > 0.01
    cancel = handle.cancel_goal_async()
    assert wait_for(cancel.done, 10.0)  # bench/planner_cancel.py measures it: 24 ms median
    response = result_of(handle, 20.0)
    assert response.status == GoalStatus.STATUS_CANCELED
    assert "cancelled" in response.result.message
    last = machine.trunk_targets[-1][1]
    assert np.hypot(last.twist.linear.x, last.twist.linear.y) < 1e-6  # at rest
    assert last.pose.position.x < 1.5 - 0.2  # stopped short of the goal
    assert velocity_step(machine.trunk_targets) < 1e-3


@pytest.mark.timeout(150)
def test_install_panel_runs_its_phases_and_docks(graph) -> None:
    _, helper, machine = graph
    assert wait_for(lambda: len(machine.trunk_targets) > 20, STARTUP)
    goal = InstallPanel.Goal(task_type=InstallPanel.Goal.TASK_WALL, panel_mass=100.0)
    goal.panel_target.header.frame_id = "odom"
    goal.panel_target.pose = pose_message(np.array([2.5, 0.0, 1.6]), rotation_from_rpy(0.0, 0.0, 0.0))
    feedback: list = []
    _, handle = send(helper, InstallPanel, "install_panel", goal, feedback)
    assert handle.accepted
    response = result_of(handle, 90.0)
    assert response.status == GoalStatus.STATUS_SUCCEEDED, response.result.message
    assert response.result.final_position_error <= 0.003
    assert response.result.final_orientation_error <= math.radians(0.5)
    assert _phase_sequence(feedback) == ["pick", "lift", "approach", "align", "dock", "transfer", "release", "retract"]
    # tracked while docking: dock starts as soon as the echo, settling after align's fast move, is within align's
    # 5 mm, and the echo lags the 8 mm/s dock by up to ~0.5 s on a loaded 2-core machine (measured: 5.4 mm at the
    # dock's start, 4.4 mm in its middle, 0.1 mm at its end; a stall of this process adds lag x 8 mm/s at any time,
    # so the bounds are on the median and the end)
    docking = [f.position_error for f in feedback if f.phase == "dock"]
    trace = [round(e * 1000, 1) for e in docking]
    assert float(np.median(docking)) < 0.005 and docking[-1] < 0.003, trace
    assert machine.suction_calls == [True, False]  # on at pick, off once at the release (the gate granted it)
    transfer = [m.payload_mass for m in machine.ee_targets if m.phase == "transfer"]
    assert transfer[0] == pytest.approx(100.0, abs=1.0) and transfer[-1] == pytest.approx(0.0, abs=1.0)
    assert all(m.suction_on for m in machine.ee_targets if m.phase == "transfer")


def _phase_sequence(feedback: list) -> list[str]:
    """The phases a goal's feedback went through, in order, each once per visit."""
    phases = [f.phase for f in feedback]
    return [p for i, p in enumerate(phases) if p and (i == 0 or phases[i - 1] != p)]


def stamp_of(message) -> float:
    return message.header.stamp.sec + message.header.stamp.nanosec * 1e-9


@pytest.mark.timeout(150)
def test_install_panel_adjusts_the_angle_while_walking_along_the_facade(graph) -> None:
    """The operator's angle adjustment: 10 deg turned in the adjust phase while the trunk
    walks along the facade; the panel then docks at the target. (The echo here lags the
    targets by up to ~0.1 s on a loaded machine, a tracking error of lag x walk speed:
    0.02 m/s keeps it inside the 3 mm docking tolerance; the tracking of the plan itself
    at 0.05 m/s is test_installation's.)"""
    _, helper, machine = graph
    assert wait_for(lambda: len(machine.trunk_targets) > 20, STARTUP)
    goal = InstallPanel.Goal(task_type=InstallPanel.Goal.TASK_WALL, panel_mass=100.0, walk_while_installing=True)
    goal.panel_target.header.frame_id = "odom"
    target_rotation = np.eye(3)  # the facade runs along odom y
    goal.panel_target.pose = pose_message(np.array([2.4, 0.1, 1.6]), target_rotation)
    goal.walk_velocity.linear.y = 0.02
    goal.angle_adjustment.z = math.radians(10.0)
    feedback: list = []
    _, handle = send(helper, InstallPanel, "install_panel", goal, feedback)
    assert handle.accepted
    response = result_of(handle, 90.0)
    # success: every phase, adjust included, ended within its tolerance (the node's monitor)
    assert response.status == GoalStatus.STATUS_SUCCEEDED, response.result.message
    assert response.result.final_position_error <= 0.003
    assert response.result.final_orientation_error <= math.radians(0.5)
    assert _phase_sequence(feedback) == [
        "pick",
        "lift",
        "approach",
        "adjust",
        "align",
        "dock",
        "transfer",
        "release",
        "retract",
    ]
    adjusting = [m for m in machine.ee_targets if m.phase == "adjust"]
    first, last = (pose_from_message(m.pose)[1] for m in (adjusting[0], adjusting[-1]))
    assert math.degrees(angle_between(first, last)) == pytest.approx(10.0, abs=0.05)  # the commanded change
    assert angle_between(last, target_rotation) < math.radians(0.05)
    window = (stamp_of(adjusting[0]), stamp_of(adjusting[-1]))
    along = [m.twist.linear.y for _, m in machine.trunk_targets if window[0] <= stamp_of(m) <= window[1]]
    assert along and min(along) >= 0.02 - 1e-6  # walking along the facade meanwhile
    errors = [(f.position_error, f.orientation_error) for f in feedback if f.phase == "adjust"]
    assert errors and np.all(np.isfinite(errors))  # the adjust phase's tracking is reported


@pytest.mark.parametrize("graph", [False], indirect=True)
def test_without_state_it_holds_and_rejects_goals(graph) -> None:
    _, helper, machine = graph
    time.sleep(1.0)
    assert machine.trunk_targets == []  # nothing to hold on to: no targets at all
    _, handle = send(helper, TurnInPlace, "turn_in_place", TurnInPlace.Goal(angle=0.3), [])
    assert not handle.accepted
    assert wait_for(lambda: any("no fresh base_state" in m for m in machine.diagnostics), 20.0)


def test_stale_state_mid_motion_stops_smoothly_and_aborts(graph) -> None:
    _, helper, machine = graph
    assert wait_for(lambda: len(machine.trunk_targets) > 20, STARTUP)
    goal = WalkTo.Goal()
    goal.goal.header.frame_id = "odom"
    goal.goal.pose = pose_message(np.array([1.5, 0.0, 0.84]), np.eye(3))
    feedback: list = []
    _, handle = send(helper, WalkTo, "walk_to", goal, feedback)
    assert handle.accepted
    assert wait_for(lambda: len(feedback) > 15, 60.0)
    machine.echo = False  # base_state stops: the planner must not extrapolate blindly
    response = result_of(handle, 20.0)
    assert response.status == GoalStatus.STATUS_ABORTED
    assert "stale" in response.result.message
    last = machine.trunk_targets[-1][1]
    assert np.hypot(last.twist.linear.x, last.twist.linear.y) < 1e-6
    assert velocity_step(machine.trunk_targets) < 1e-3


def wall_goal() -> InstallPanel.Goal:
    goal = InstallPanel.Goal(task_type=InstallPanel.Goal.TASK_WALL, panel_mass=100.0)
    goal.panel_target.header.frame_id = "odom"
    goal.panel_target.pose = pose_message(np.array([2.5, 0.0, 1.6]), np.eye(3))
    return goal


@pytest.mark.timeout(150)
def test_a_wbc_that_stops_controlling_pauses_the_plan_and_aborts_with_the_panel_held(graph) -> None:
    """WBC HOLDING during the approach: the plan clock stops (the ee targets freeze, at
    rest), the goal aborts after health.abort_timeout with the reason, and the suction is
    never switched off."""
    _, helper, machine = graph
    assert wait_for(lambda: len(machine.trunk_targets) > 20, STARTUP)
    feedback: list = []
    _, handle = send(helper, InstallPanel, "install_panel", wall_goal(), feedback)
    assert handle.accepted
    assert wait_for(lambda: any(f.phase == "approach" for f in feedback), 60.0)
    machine.wbc_mode = WbcStatus.MODE_HOLDING
    response = result_of(handle, 30.0)
    assert response.status == GoalStatus.STATUS_ABORTED
    assert "stopped following" in response.result.message and "WBC HOLDING" in response.result.message
    assert "panel held" in response.result.message
    assert machine.suction_calls == [True]  # on at pick; never off
    assert any("paused: the machine is not following (WBC HOLDING)" in m for m in machine.diagnostics)
    count = len(machine.ee_targets)
    assert wait_for(lambda: len(machine.ee_targets) > count + 20, 30.0)
    frozen = machine.ee_targets[count:]
    positions = np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z] for m in frozen])
    assert np.abs(positions - positions[0]).max() < 1e-9  # frozen where the plan stopped
    assert all(m.twist.linear.x == m.twist.linear.y == m.twist.linear.z == 0.0 for m in frozen)
    assert all(m.payload_mass == pytest.approx(100.0) for m in frozen)  # the WBC still models the panel
    _, second = send(helper, TurnInPlace, "turn_in_place", TurnInPlace.Goal(angle=0.2), [])
    assert not second.accepted  # nothing starts while the machine does not follow
    machine.wbc_mode = WbcStatus.MODE_CONTROLLING  # the operator's enable: the machine follows again
    assert wait_for(lambda: any("bringing the held plan to rest" in m for m in machine.diagnostics), 20.0)
    count = len(machine.ee_targets)
    assert wait_for(lambda: len(machine.ee_targets) > count + 20, 30.0)
    assert all(m.payload_mass == pytest.approx(100.0) for m in machine.ee_targets[count:])  # still the panel


@pytest.mark.timeout(150)
def test_the_release_is_refused_while_the_arm_still_carries_the_panel(graph) -> None:
    """No mount: the arm's efforts still show the whole panel after the transfer. The gate
    refuses, the plan holds at the release point, the goal ends with the panel held."""
    _, helper, machine = graph
    machine.mount = False
    assert wait_for(lambda: len(machine.trunk_targets) > 20, STARTUP)
    feedback: list = []
    _, handle = send(helper, InstallPanel, "install_panel", wall_goal(), feedback)
    assert handle.accepted
    response = result_of(handle, 90.0)
    assert response.status == GoalStatus.STATUS_ABORTED
    assert "release refused: the arm still carries 100 kg of 100 kg" in response.result.message
    assert "the mount has not taken the panel" in response.result.message
    assert machine.suction_calls == [True]
    assert machine.suction  # still holding
    assert "retract" not in _phase_sequence(feedback)


def walk_goal(x: float) -> WalkTo.Goal:
    goal = WalkTo.Goal()
    goal.goal.header.frame_id = "odom"
    goal.goal.pose = pose_message(np.array([x, 0.0, 0.84]), np.eye(3))
    return goal


@pytest.mark.timeout(120)
def test_planning_stays_responsive_to_far_goals_cancel_and_sigint(graph) -> None:
    """A walk_to 1000 km away is refused at once with the reason; a 19.5 m one takes many
    seconds to plan: a cancel answers before its plan is done, and SIGINT stops the planner
    process although the abandoned plan still computes."""
    config, helper, machine = graph
    assert wait_for(lambda: len(machine.trunk_targets) > 20, STARTUP)
    _, far = send(helper, WalkTo, "walk_to", walk_goal(1e6), [])
    response = result_of(far, 10.0)
    assert response.status == GoalStatus.STATUS_ABORTED
    assert "beyond walk.max_distance 20.0 m" in response.result.message
    _, handle = send(helper, WalkTo, "walk_to", walk_goal(config.walk.max_distance - 0.5), [])
    assert handle.accepted
    cancel = handle.cancel_goal_async()
    assert wait_for(cancel.done, 10.0)  # bench/planner_cancel.py measures it: 24 ms median
    response = result_of(handle, 5.0)  # planning this walk takes > 10 s here
    assert response.status == GoalStatus.STATUS_CANCELED
    assert response.result.message == "cancelled while planning: nothing moved"
    _, second = send(helper, TurnInPlace, "turn_in_place", TurnInPlace.Goal(angle=0.2), [])
    assert not second.accepted  # the abandoned plan still computes
    assert wait_for(lambda: any("still being planned" in m for m in machine.diagnostics), 20.0)
    machine.process.send_signal(signal.SIGINT)
    assert machine.process.wait(timeout=5.0) is not None  # stopped, not waiting for the plan
