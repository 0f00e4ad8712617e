"""The `hydraulics_driver` node: a thin ROS shell around HydraulicsDriverCore and the CAN bus.

A lifecycle node (rclpy.lifecycle, the states of ROS 2's managed nodes):
- configure reads the parameters, opens the buses and starts the cycle: the heartbeat to the
  motion controllers, feedback in, joint_states / cylinder_states / diagnostics / driver_status out;
  the axes stay as they are (DISABLED at power-up) and joint_commands are not followed;
- activate enables the axes (CiA 408 ENABLE; ACTIVE once the commands are near the measured
  extensions), and joint_commands are followed; refused (the node stays inactive) with latched faults;
- deactivate holds the axes (ENABLED/HOLD: the controllers keep the loads they carried) and stops
  following; activate again resumes (an operator enable, as after a watchdog HOLD);
- cleanup and shutdown hold the axes for the last time and close the buses.
With `autoconfigure` (default true) the process configures itself at start-up; activating is the
operator's step (`ros2 lifecycle set /hydraulics_driver activate`).

Subscribes `joint_commands` (depth 1: the newest only; stale or future stamps rejected);
publishes `joint_states`, `cylinder_states`, `diagnostics` and `driver_status`
(curtainbot_msgs/DriverStatus, reliable, depth 1, at status_rate and on every change);
services `enable` and `suction` (std_srvs/SetBool), `estop` and `reset_faults` (std_srvs/Trigger),
each under the node's private name too (`~/enable`: /hydraulics_driver/enable, ...); `enable`
resumes after a watchdog HOLD or a fault reset while the node is active.
Frames are received by python-can notifier threads into a queue that the executor drains;
nothing here blocks, and no callback lets an exception out.
"""

from __future__ import annotations

import contextlib
import time
from collections import deque
from collections.abc import Callable

import can
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import SetParametersResult
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger

from curtainbot_hydraulics.can_bus import CanBusSet
from curtainbot_hydraulics.can_database import default_database_path
from curtainbot_hydraulics.codec import Codec
from curtainbot_hydraulics.driver_config import DriverConfig, merge_driver_config, parameter_names
from curtainbot_hydraulics.driver_core import ERROR, WARN, HydraulicsDriverCore, OutFrame
from curtainbot_hydraulics.exceptions import (
    BusError,
    CommandRejectedError,
    HydraulicsError,
    StaleCommandError,
)
from curtainbot_hydraulics.ros_conversions import (
    CylinderStatesMessage,
    to_diagnostic_array,
    to_driver_status,
    to_joint_state,
)
from curtainbot_model.config import default_config_path, load_robot_config
from curtainbot_model.exceptions import ModelError
from curtainbot_msgs.msg import CylinderStates, DriverStatus, JointCommand
from curtainbot_ros_tools.node_process import ros_process, spin_until_stopped
from curtainbot_ros_tools.source_monitor import SourceMonitor
from curtainbot_ros_tools.unique_name import claim_unique_node_name

SUCCESS, FAILURE = TransitionCallbackReturn.SUCCESS, TransitionCallbackReturn.FAILURE


class HydraulicsDriverNode(LifecycleNode):
    def __init__(
        self,
        node_name: str = "hydraulics_driver",
        *,
        context=None,
        parameter_overrides: dict | None = None,
        bus_factory: Callable[..., can.BusABC] = can.Bus,
        steady_clock: Callable[[], float] = time.monotonic,
        polled_buses: bool = False,
        command_clock: Callable[[], float] | None = None,
    ) -> None:
        """Unconfigured: the parameters declared, nothing opened (`configure_or_raise` or the
        lifecycle's configure). polled_buses: no receive threads; whoever sends the frames in this
        process calls `take_feedback` (the simulated machine, which shares the process and the
        virtual bus). command_clock: the clock [s] that joint_commands' stamps are judged on;
        default the node's ROS clock (the simulation's time with use_sim_time)."""
        super().__init__(node_name, context=context)
        defaults = DriverConfig().as_parameters()
        overrides = parameter_overrides or {}
        for name in parameter_names():
            self.declare_parameter(name, overrides.get(name, defaults[name]))
        self.declare_parameter("autoconfigure", overrides.get("autoconfigure", True))
        self.add_on_set_parameters_callback(self._parameters_callback)
        self.bus_factory = bus_factory
        self.steady_clock = steady_clock
        self.polled_buses = polled_buses
        self.command_clock = command_clock or (lambda: self.get_clock().now().nanoseconds * 1e-9)
        self.config: DriverConfig | None = None
        self.core: HydraulicsDriverCore | None = None
        self.buses: CanBusSet | None = None
        self.configure_error: Exception | None = None
        self.following = False  # lifecycle active: joint_commands are followed
        self._entities: list = []  # publishers, subscription, services and timers of the configured node
        self.latencies: deque[float] = deque(maxlen=20000)  # [s] joint_commands received -> last frame sent
        self.estop_received_at: float | None = None
        self.sources = SourceMonitor(self, ("joint_commands",))  # warns when a second source commands

    def configure_or_raise(self) -> None:
        """The lifecycle's configure, now; its error (a bad parameter, a missing file) raised."""
        if self.trigger_configure() != SUCCESS:
            raise self.configure_error or HydraulicsError("hydraulics_driver: configure failed")

    # Lifecycle ---------------------------------------------------------------------------------
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        try:
            self._configure()
        except (HydraulicsError, ModelError, OSError) as error:
            self.configure_error = error
            self.get_logger().error(f"configure failed: {error}")
            self._release()
            return FAILURE
        self.configure_error = None
        return SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        now = self.steady_clock()
        result, frames = self.core.request_enable(now)
        self._send(frames)
        self._log_events()
        if not result.ok:
            self.get_logger().warning(f"activate refused: {result.reason}")
            return FAILURE
        self.following = True
        self.publish_status(now)
        return super().on_activate(state)

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.following = False
        self._hold()
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._release()
        return super().on_cleanup(state)

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._release()
        return super().on_shutdown(state)

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._release()
        return super().on_error(state)

    def _configure(self) -> None:
        values = {name: self.get_parameter(name).value for name in parameter_names()}
        self.config = merge_driver_config(values)  # raises HydraulicsConfigError naming the parameter
        robot = load_robot_config(self.config.robot_config or default_config_path())
        codec = Codec.from_file(self.config.dbc_file or default_database_path())
        now = self.steady_clock()
        self.core = HydraulicsDriverCore(self.config, robot, codec, now)
        self.buses = CanBusSet(
            self.config.interface,
            self.config.channels,
            self.config.bitrate,
            self.config.fd,
            self.config.data_bitrate,
            self.config.reopen_backoff_initial,
            self.config.reopen_backoff_max,
            self.config.can_log_file,
            self.bus_factory,
            threaded=not self.polled_buses,
        )
        for channel, error in self.buses.open(now):
            self.core.report_bus_error(channel, error, now)
        self._published_changes = -1
        self.joint_state_pub = self._keep(self.create_publisher(JointState, "joint_states", 10))
        self.cylinder_state_pub = self._keep(self.create_publisher(CylinderStates, "cylinder_states", 10))
        self.cylinder_states = CylinderStatesMessage(self.core)
        self.diagnostics_pub = self._keep(self.create_publisher(DiagnosticArray, "diagnostics", 10))
        self.status_pub = self._keep(
            self.create_publisher(
                DriverStatus, "driver_status", QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
            )
        )
        self._keep(self.create_subscription(JointCommand, "joint_commands", self.joint_commands_callback, 1))
        for service_type, name, callback in (
            (SetBool, "enable", self.enable_callback),
            (SetBool, "suction", self.suction_callback),
            (Trigger, "estop", self.estop_callback),
            (Trigger, "reset_faults", self.reset_faults_callback),
        ):
            self._keep(self.create_service(service_type, f"~/{name}", callback))  # the node's private name
            self._keep(self.create_service(service_type, name, callback))  # the agreed name, kept
        self._keep(self.create_timer(1.0 / self.config.setpoint_rate, self.control_timer_callback))
        # joint_states / cylinder_states and diagnostics go out from the control timer when their
        # rates are at most the set-point rate (fewer executor wake-ups, and the states right after
        # the feedback is taken in); faster than that, on timers of their own.
        self._publish_period = 1.0 / self.config.publish_rate
        self._diagnostics_period = 1.0 / self.config.diagnostics_rate
        self._next_publish = self._next_diagnostics = now
        self._publish_on_control = self.config.publish_rate <= self.config.setpoint_rate
        self._diagnostics_on_control = self.config.diagnostics_rate <= self.config.setpoint_rate
        if not self._publish_on_control:
            self._keep(self.create_timer(self._publish_period, self.publish_timer_callback))
        if not self._diagnostics_on_control:
            self._keep(self.create_timer(self._diagnostics_period, self.diagnostics_timer_callback))
        self._status_period = 1.0 / self.config.status_rate
        self._next_status = now
        self._status_changes = -1
        self._log_events()
        self.get_logger().info(
            f"hydraulics_driver on {self.config.interface} {list(self.config.channels)} ({self.config.layout}), "
            f"set-points at {self.config.setpoint_rate} Hz; worst-case bus load "
            + ", ".join(f"{ld.channel} {100 * ld.worst_case_load:.1f} %" for ld in self.core.bus_loads)
        )

    def _keep(self, entity):
        self._entities.append(entity)
        return entity

    def _release(self) -> None:
        """Hold the axes, close the buses and destroy what configure made: unconfigured again."""
        self.following = False
        self.hold_and_close()
        for entity in reversed(self._entities):
            destroy = {
                "Publisher": self.destroy_publisher,
                "Subscription": self.destroy_subscription,
                "Service": self.destroy_service,
                "Timer": self.destroy_timer,
            }[type(entity).__name__]
            destroy(entity)
        self._entities.clear()
        self.core = self.buses = None

    # Callbacks -------------------------------------------------------------------------------
    def joint_commands_callback(self, msg: JointCommand) -> None:
        received = self.steady_clock()
        if not self.following:
            self.core.stats["commands_while_inactive"] += 1
            return
        try:
            age = self.command_clock() - (msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec)
            frames = self.core.handle_command(msg.name, msg.position, msg.velocity, msg.effort, received, age)
            if frames:
                self._send(frames)
                self.latencies.append(self.steady_clock() - received)
        except StaleCommandError:
            pass  # one WARN per episode, from the core's events
        except CommandRejectedError as error:
            self.get_logger().warning(f"joint_commands rejected: {error}", throttle_duration_sec=1.0)
        except Exception as error:
            self._report_unexpected("joint_commands", error)
        self._log_events()

    def take_feedback(self) -> None:
        """Take in the frames that arrived and publish the joint and cylinder states when the
        feedback is new: joint_states leave as soon as the feedback is in (the simulated
        machine calls this right after sending it, before it publishes the time)."""
        try:
            now = self.steady_clock()
            version = self.core.monitor.version
            self.core.handle_frames([f[:3] for f in self.buses.drain() if not f.is_error_frame], now)
            if self._publish_on_control and self.core.monitor.version != version:
                self._next_publish = now + 0.5 * self._publish_period  # the control timer does not repeat it
                self.publish_timer_callback()
        except Exception as error:
            self._report_unexpected("feedback", error)

    def control_timer_callback(self) -> None:
        try:
            now = self.steady_clock()
            self.core.handle_frames([f[:3] for f in self.buses.drain() if not f.is_error_frame], now)
            failed, reopened = self.buses.poll(now)
            for channel, reason in failed:
                if self.core.bus_down[channel] is None:
                    self.core.report_bus_error(channel, reason, now)
            for channel in reopened:
                self.core.report_bus_reopened(channel, now)
            self._send(self.core.tick(now))
            self._log_events()
            diagnostics_due = self._diagnostics_on_control and now >= self._next_diagnostics
            if diagnostics_due:
                self._next_diagnostics = _next_time(self._next_diagnostics, self._diagnostics_period, now)
            if diagnostics_due or self.core.machine.changes != self._published_changes:
                self.diagnostics_timer_callback()
            if now >= self._next_status or self.core.machine.changes != self._status_changes:
                self._next_status = _next_time(self._next_status, self._status_period, now)
                self.publish_status(now)
            if self._publish_on_control and now >= self._next_publish:
                self._next_publish = _next_time(self._next_publish, self._publish_period, now)
                self.publish_timer_callback()
        except Exception as error:
            self._report_unexpected("control timer", error)

    def publish_timer_callback(self) -> None:
        try:
            feedback = self.core.joint_feedback()
            if feedback is None:
                return
            stamp = self.get_clock().now().to_msg()
            self.joint_state_pub.publish(to_joint_state(self.core.robot.joint_names, feedback, stamp))
            self.cylinder_state_pub.publish(self.cylinder_states.update(feedback.cylinder_force, stamp))
        except Exception as error:
            self._report_unexpected("publish timer", error)

    def diagnostics_timer_callback(self) -> None:
        try:
            self._published_changes = self.core.machine.changes
            stamp = self.get_clock().now().to_msg()
            entries = self.core.diagnostics(self.steady_clock())
            self.diagnostics_pub.publish(to_diagnostic_array(entries, "curtainbot_hydraulics", stamp))
        except Exception as error:
            self._report_unexpected("diagnostics timer", error)

    def publish_status(self, now: float) -> None:
        self._status_changes = self.core.machine.changes
        self.status_pub.publish(to_driver_status(self.core.status(now), self.get_clock().now().to_msg()))

    def enable_callback(self, request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        if request.data and not self.following:
            response.success = False
            response.message = "refused: the driver is inactive; the lifecycle's activate enables it"
            self.get_logger().warning(f"enable {response.message}")
            return response
        now = self.steady_clock()
        result, frames = self.core.request_enable(now) if request.data else self.core.request_disable(now)
        self._send(frames)
        self._log_events()
        response.success, response.message = result.ok, result.reason
        return response

    def suction_callback(self, request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        result, frames = self.core.request_suction(bool(request.data), self.steady_clock())
        self._send(frames)
        self._log_events()
        response.success, response.message = result.ok, result.reason
        return response

    def estop_callback(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self.estop_received_at = time.time()  # [s] wall clock, comparable with python-can's timestamps
        result, frames = self.core.request_estop(self.steady_clock(), "service")
        self._send(frames)  # within the call: well inside one set-point period
        self._log_events()
        response.success, response.message = result.ok, result.reason
        return response

    def reset_faults_callback(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        result, frames = self.core.request_reset(self.steady_clock())
        self._send(frames)
        self._log_events()
        response.success, response.message = result.ok, result.reason
        return response

    def _parameters_callback(self, parameters) -> SetParametersResult:
        """Parameters are read by configure: set while unconfigured (or after a cleanup)."""
        if self.core is None:
            return SetParametersResult(successful=True)
        names = ", ".join(p.name for p in parameters)
        return SetParametersResult(successful=False, reason=f"{names}: read at configure; cleanup, set, configure")

    # Helpers ---------------------------------------------------------------------------------
    def _send(self, frames: list[OutFrame]) -> None:
        now = None
        for frame in frames:
            if self.core.bus_down[frame.channel] is not None:
                continue  # no traffic on a failed channel until it is reopened
            try:
                self.buses.send(frame.channel, frame.frame_id, frame.data)
                self.core.count_sent(frame.channel)
            except BusError as error:
                now = now if now is not None else self.steady_clock()
                self.core.channel_stats[frame.channel]["send_errors"] += 1
                self.core.report_bus_error(frame.channel, str(error), now)

    def _log_events(self) -> None:
        logger = self.get_logger()
        while self.core.events:
            level, text = self.core.events.popleft()
            if level >= ERROR:
                logger.error(text)
            elif level == WARN:
                logger.warning(text)
            else:
                logger.info(text)

    def _report_unexpected(self, where: str, error: Exception) -> None:
        self.core.stats["internal_errors"] += 1
        self.core.last_rejection = f"{where}: {type(error).__name__}: {error}"
        self.get_logger().error(f"{where}: {type(error).__name__}: {error}", throttle_duration_sec=1.0)

    def _hold(self) -> None:
        """Bring the axes to HOLD with their loads (the control frames go out now); resuming
        needs an activate or an enable."""
        with contextlib.suppress(HydraulicsError):
            now = self.steady_clock()
            _, frames = self.core.request_hold(now)
            self._send(frames or self.core.control_frames(now))
            self._log_events()

    def hold_and_close(self) -> None:
        """The axes to HOLD for the last time and the buses closed (no ROS needed: also after the
        context has shut down); nothing when unconfigured."""
        if self.core is not None:
            self._hold()
        if self.buses is not None:
            self.buses.close()

    def destroy_node(self) -> None:
        if self.buses is not None:
            self.buses.close()
        super().destroy_node()


def _next_time(previous: float, period: float, now: float) -> float:
    """The next due time of a periodic task (as the core's heartbeat): one period on, at the latest now."""
    return max(previous + period, now)


def main(args=None) -> None:
    with ros_process(args) as stop:
        node = None
        try:
            node = HydraulicsDriverNode()
            claim_unique_node_name(node)  # before it acts: a second driver refuses to start
            if node.get_parameter("autoconfigure").value:
                node.configure_or_raise()
            spin_until_stopped(node, stop)
        except HydraulicsError as error:
            print(f"hydraulics_driver: {error}")
            raise SystemExit(1) from error
        finally:
            if node is not None:
                node.hold_and_close()
                node.destroy_node()


if __name__ == "__main__":
    main()
