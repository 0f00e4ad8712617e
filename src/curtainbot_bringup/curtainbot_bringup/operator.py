"""The operator of a simulated run: activates the driver (its lifecycle), sends the scenario's goal to the
planner's action, follows its feedback and the simulation's clock, and says how it ended.
rclpy, in the scenario runner's process; it talks to the graph only through its interfaces."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import rclpy
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_srvs.srv import SetBool, Trigger

from curtainbot_bringup.exceptions import GraphError
from curtainbot_bringup.fault_injection import Fault
from curtainbot_msgs.action import InstallPanel, TurnInPlace
from curtainbot_msgs.msg import DriverStatus, WbcStatus
from curtainbot_planner.rotations import quaternion_from_rotation
from curtainbot_ros_tools.lifecycle_client import LifecycleClient
from curtainbot_sim.scenarios import Goal


@dataclass
class Progress:
    sim_time: float = 0.0  # [s]
    phase: str = ""
    fraction: float = 0.0
    position_error: float = math.nan  # [m] as the planner measures it
    margin: float = math.nan  # [m] WBC support margin


@dataclass
class Outcome:
    success: bool
    message: str
    result: dict = field(default_factory=dict)
    goal_sent_at: float = math.nan  # [s] sim time
    finished_at: float = math.nan
    fault_at: float = math.nan  # [s] sim time the fault was injected (nan: none)
    fault_response: str = ""  # the service's answer (estop, vacuum_leak), "" for a kill
    result_received: bool = False  # False: no result came (a killed planner loses the goal)


DRIVER_NODE = "/hydraulics_driver"  # a lifecycle node: activating it enables the axes
ANSWER_WAIT = 5.0  # [s] for a service's answer before asking again (idempotent requests only)


class WaitTimeoutError(GraphError):
    """What the operator waited for did not come in time (a failed graph is a GraphError)."""


ESTOP_SERVICE = "estop"  # the driver's (std_srvs/Trigger)
VACUUM_LEAK_SERVICE = "/sim/vacuum_leak"  # the simulation's (std_srvs/SetBool: true opens a leak)


def _time(stamp) -> float:
    return stamp.sec + 1e-9 * stamp.nanosec


def install_goal(goal: Goal) -> InstallPanel.Goal:
    message = InstallPanel.Goal()
    message.task_type = int(goal.task)
    message.panel_target.header.frame_id = "odom"
    target = message.panel_target.pose
    target.position.x, target.position.y, target.position.z = (float(v) for v in goal.target_position)
    o = target.orientation
    o.x, o.y, o.z, o.w = (float(v) for v in quaternion_from_rotation(goal.target_rotation))
    message.panel_mass = float(goal.panel_mass)
    vx, vy, wz = goal.walk_velocity
    message.walk_while_installing = any(v != 0.0 for v in goal.walk_velocity)
    message.walk_velocity.linear.x, message.walk_velocity.linear.y, message.walk_velocity.angular.z = vx, vy, wz
    adjustment = message.angle_adjustment
    adjustment.x, adjustment.y, adjustment.z = (float(v) for v in goal.angle_adjustment)
    return message


class Operator:
    """An rclpy node of its own context that drives one run of the graph."""

    def __init__(self, on_progress: Callable[[Progress], None] | None = None) -> None:
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context)
        self.node = Node("scenario_operator", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.progress = Progress()
        self.on_progress = on_progress
        self.node.create_subscription(Clock, "/clock", self._clock, 10)
        self.node.create_subscription(WbcStatus, "wbc_status", self._status, 10)
        self.node.create_subscription(DriverStatus, "driver_status", self._driver_status, 10)
        self.driver_lifecycle = LifecycleClient(self.node, DRIVER_NODE)
        self.estop_client = self.node.create_client(Trigger, ESTOP_SERVICE)
        self.leak_client = self.node.create_client(SetBool, VACUUM_LEAK_SERVICE)
        self.phase_started: dict[str, float] = {}  # phase -> sim time of its first feedback
        self.install_client = ActionClient(self.node, InstallPanel, "install_panel")
        self.turn_client = ActionClient(self.node, TurnInPlace, "turn_in_place")
        self.wbc_seen = False
        self.wbc_controlling = False  # the last status was a solve, not a hold (all inputs fresh)
        self.driver_active = False  # the driver follows joint_commands (the planner accepts goals only then)

    def _clock(self, msg: Clock) -> None:
        self.progress.sim_time = _time(msg.clock)

    def _status(self, msg: WbcStatus) -> None:
        self.wbc_seen = True
        self.wbc_controlling = msg.mode == WbcStatus.MODE_CONTROLLING
        if self.wbc_controlling:
            self.progress.margin = msg.support_margin

    def _driver_status(self, msg: DriverStatus) -> None:
        self.driver_active = msg.active

    def _wait(self, condition: Callable[[], bool], timeout: float, what: str, check: Callable[[], None]) -> None:
        end = time.monotonic() + timeout
        while not condition():
            if time.monotonic() > end:
                raise WaitTimeoutError(f"timed out after {timeout:.0f} s waiting for {what}")
            self.executor.spin_once(timeout_sec=0.05)
            check()

    def _call(self, future, timeout: float, what: str, check: Callable[[], None]):
        self._wait(future.done, timeout, what, check)
        return future.result()

    def _answered(self, make_future: Callable[[], object], timeout: float, what: str, check: Callable[[], None]):
        """A service's answer, asking again every ANSWER_WAIT [s] until `timeout`: a request sent
        just after discovery can lose its response (the server's reply writer not yet matched
        with our reader; seen on a loaded machine), so only idempotent requests come here."""
        end = time.monotonic() + timeout
        while True:
            future = make_future()
            try:
                self._wait(future.done, min(ANSWER_WAIT, max(end - time.monotonic(), 0.0)), what, check)
                return future.result()
            except WaitTimeoutError:
                if time.monotonic() >= end:
                    raise GraphError(f"no answer to {what} within {timeout:.0f} s") from None

    def _driver_lifecycle_state(self, check: Callable[[], None], timeout: float) -> str:
        state = self._answered(self.driver_lifecycle.get_state, timeout, "the driver's lifecycle state", check)
        return state.current_state.label

    def enable(self, check: Callable[[], None], timeout: float = 60.0) -> None:
        """Wait until the graph is up and the WBC commands, then activate the driver (configured
        at its start-up): the operator's enable. An activate whose answer is lost is judged by
        the state it left (activating twice would be refused)."""
        self._wait(self.driver_lifecycle.is_ready, timeout, "the driver's lifecycle services", check)
        self._wait(lambda: self.wbc_seen, timeout, "the WBC's first status", check)
        end = time.monotonic() + timeout
        while (state := self._driver_lifecycle_state(check, max(end - time.monotonic(), 1.0))) == "inactive":
            if time.monotonic() >= end:
                raise GraphError(f"the driver did not activate within {timeout:.0f} s (its log says why)")
            future = self.driver_lifecycle.change_state("activate")
            try:
                self._wait(future.done, ANSWER_WAIT, "activate", check)
            except WaitTimeoutError:
                continue  # no answer: the state says whether it took
            if not future.result().success:
                raise GraphError("the driver refused to activate (its log says why)")
        if state != "active":
            raise GraphError(f"the driver is {state}, neither inactive (configured) nor active")

    def wait_controlling(self, check: Callable[[], None], timeout: float = 120.0) -> None:
        """Until the WBC solves on fresh inputs (the planner streams targets, so it has the state) and
        the driver follows its commands: the planner accepts a goal only from a machine that follows."""
        self._wait(lambda: self.wbc_controlling, timeout, "the WBC controlling on the planner's targets", check)
        self._wait(lambda: self.driver_active, timeout, "the driver following joint_commands", check)

    def wait_sim_time(self, until: float, check: Callable[[], None], timeout: float) -> None:
        self._wait(lambda: self.progress.sim_time >= until, timeout, f"sim time {until:.1f} s", check)

    def run_goal(
        self,
        goal: Goal,
        time_limit: float,
        check: Callable[[], None],
        wall_timeout: float,
        fault: Fault | None = None,
        kill: Callable[[str], None] | None = None,
    ) -> Outcome:
        """Send the goal and follow it to its result (or to the sim-time limit). With a
        `fault`: inject it `fault.after` into its phase (`kill(process)` for kill_*), then
        follow `fault.observe` [s] of sim time, whatever the goal does, and end there."""
        if fault is not None:
            return self._run_goal_with_fault(goal, time_limit, check, wall_timeout, fault, kill)
        if goal.action == "stand":
            start = self.progress.sim_time
            self._wait(
                lambda: self.progress.sim_time >= start + time_limit, wall_timeout, "the stand", self._tick(check)
            )
            return Outcome(True, "stood", goal_sent_at=start, finished_at=self.progress.sim_time)
        if goal.action == "install_panel":
            client, message = self.install_client, install_goal(goal)
        else:
            client, message = self.turn_client, TurnInPlace.Goal(angle=float(goal.angle))
        self._wait(client.server_is_ready, 60.0, f"the planner's {goal.action} action", check)
        sent_at = self.progress.sim_time
        handle = self._call(
            client.send_goal_async(message, feedback_callback=self._feedback), 60.0, "the goal response", check
        )
        if not handle.accepted:
            return Outcome(False, f"{goal.action} goal rejected by the planner", goal_sent_at=sent_at)
        result_future = handle.get_result_async()
        deadline = sent_at + time_limit
        tick = self._tick(check)
        self._wait(
            lambda: result_future.done() or self.progress.sim_time > deadline, wall_timeout, "the goal's result", tick
        )
        if not result_future.done():
            self._call(handle.cancel_goal_async(), 30.0, "the cancel", check)
            return Outcome(False, f"no result within {time_limit:.0f} s of sim time", goal_sent_at=sent_at)
        result = result_future.result().result
        fields = {name: getattr(result, name) for name in result.get_fields_and_field_types()}
        return Outcome(bool(result.success), result.message, fields, sent_at, self.progress.sim_time)

    def _send_goal(self, goal: Goal, check: Callable[[], None]):
        if goal.action != "install_panel":
            raise GraphError(f"a fault needs an install_panel goal (its phases), not {goal.action}")
        self._wait(self.install_client.server_is_ready, 60.0, "the planner's install_panel action", check)
        sent_at = self.progress.sim_time
        handle = self._call(
            self.install_client.send_goal_async(install_goal(goal), feedback_callback=self._feedback),
            60.0,
            "the goal response",
            check,
        )
        return handle, sent_at

    def _run_goal_with_fault(self, goal, time_limit, check, wall_timeout, fault: Fault, kill) -> Outcome:
        handle, sent_at = self._send_goal(goal, check)
        if not handle.accepted:
            return Outcome(False, f"{goal.action} goal rejected by the planner", goal_sent_at=sent_at)
        result_future = handle.get_result_async()
        tick = self._tick(check)
        injected: list[tuple[float, str]] = []

        def due() -> bool:
            started = self.phase_started.get(fault.phase)
            return started is not None and self.progress.sim_time >= started + fault.after

        def done() -> bool:
            if not injected:
                if due():
                    injected.append((self.progress.sim_time, self._inject(fault, kill, check)))
                    return False
                return result_future.done() or self.progress.sim_time > sent_at + time_limit
            return self.progress.sim_time >= injected[0][0] + fault.observe

        self._wait(done, wall_timeout, f"{fault.action} in {fault.phase} and {fault.observe:.0f} s after it", tick)
        fault_at, response = injected[0] if injected else (math.nan, "")
        if not result_future.done():  # no cancel: the fault's own outcome is what is judged
            message = "" if injected else f"phase {fault.phase} not reached: no fault injected"
            return Outcome(False, message, goal_sent_at=sent_at, fault_at=fault_at, fault_response=response)
        result = result_future.result().result
        fields = {name: getattr(result, name) for name in result.get_fields_and_field_types()}
        return Outcome(
            bool(result.success),
            result.message,
            fields,
            sent_at,
            self.progress.sim_time,
            fault_at=fault_at,
            fault_response=response,
            result_received=True,
        )

    def _inject(self, fault: Fault, kill: Callable[[str], None] | None, check: Callable[[], None]) -> str:
        """Do the fault's action now; return the service's answer ("" for a kill)."""
        if fault.killed_process is not None:
            if kill is None:
                raise GraphError(f"{fault.action}: no way to kill processes was given")
            kill(fault.killed_process)
            return ""
        if fault.action == "estop":
            client, request = self.estop_client, Trigger.Request()
        else:
            client, request = self.leak_client, SetBool.Request(data=True)
        if not client.service_is_ready():
            raise GraphError(f"{fault.action}: service {client.srv_name} is not available")
        response = self._call(client.call_async(request), 10.0, f"the {fault.action} call", check)
        return f"{'granted' if response.success else 'refused'}: {response.message}"

    def _feedback(self, message) -> None:
        feedback = message.feedback
        phase = getattr(feedback, "phase", "")
        if phase and phase not in self.phase_started:
            self.phase_started[phase] = self.progress.sim_time
        self.progress.phase = getattr(feedback, "phase", "turning")
        self.progress.fraction = feedback.progress
        self.progress.position_error = getattr(feedback, "position_error", math.nan)

    def _tick(self, check: Callable[[], None]) -> Callable[[], None]:
        def tick() -> None:
            check()
            if self.on_progress is not None:
                self.on_progress(self.progress)

        return tick

    def close(self) -> None:
        self.node.destroy_node()
        self.executor.shutdown()
        rclpy.shutdown(context=self.context)
