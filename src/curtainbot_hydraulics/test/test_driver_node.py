"""Topic-level tests: the driver node and the simulated machine in one executor over real DDS on
localhost, the mock (virtual) CAN bus between them and a sniffer on every channel."""

from __future__ import annotations

import threading
import time

import can
import numpy as np
import pytest
import rclpy.parameter
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ros_helpers import spin_until
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger

from curtainbot_hydraulics.driver_config import DriverConfig
from curtainbot_hydraulics.driver_node import HydraulicsDriverNode
from curtainbot_hydraulics.exceptions import HydraulicsConfigError
from curtainbot_hydraulics.faults import FaultKind
from curtainbot_hydraulics.simulated_controller import ControllerTiming
from curtainbot_hydraulics.simulated_machine import SimulatedMachineNode
from curtainbot_model.config import default_config_path, load_robot_config
from curtainbot_model.cylinder_geometry import CylinderGeometry
from curtainbot_msgs.msg import CylinderStates, DriverStatus, JointCommand
from curtainbot_ros_tools.lifecycle_client import LifecycleClient

pytestmark = [pytest.mark.ros, pytest.mark.timeout(60)]

# [s] of the simulated machine's time, for the tests that trip the watchdog: three of its largest
# steps (a stalled executor makes it catch up by at most 50 ms a step), so no stall trips it.
WATCHDOG_TIMEOUT = 0.15


class Sniffer(can.Listener):
    """Every frame seen on the channels, with python-can's receive timestamp [s, time.time()]."""

    def __init__(self) -> None:
        self.frames: list[tuple[float, int, int, bytes]] = []
        self.lock = threading.Lock()

    def on_message_received(self, msg: can.Message) -> None:
        with self.lock:
            self.frames.append((msg.timestamp, self.index_of[msg.channel], msg.arbitration_id, bytes(msg.data)))

    def since(self, t: float) -> list[tuple[float, int, int, bytes]]:
        with self.lock:
            return [f for f in self.frames if f[0] >= t]


class Machine:
    def __init__(self, context, channels, configure: bool = True, **parameters) -> None:
        self.context = context
        # One executor thread runs the driver, the simulated machine and the probe; on a loaded
        # machine it stalls for tenths of a second. The driver supervises on the simulated
        # machine's time (as in the `machine` process), which a stall holds back as it holds back
        # the controllers, so a stall is not a lost heartbeat; the timeouts leave room on top.
        config = {
            "channels": list(channels),
            # A watchdog HOLD now waits for an operator enable, so a test that is not about the
            # watchdog must not trip it on a stall of the shared executor (measured > 0.1 s under load).
            "command_timeout": 0.5,
            "heartbeat_timeout": 0.3,
            "feedback_timeout": 0.3,
            "max_command_age": 0.3,  # the probe's commands wait for the one executor thread too
            "max_command_future": 0.3,
            **parameters,
        }
        sim_config = DriverConfig(channels=tuple(channels))
        timing = ControllerTiming(pc_heartbeat_timeout=0.3, setpoint_timeout=0.15)
        self.sim = SimulatedMachineNode(context=context, config=sim_config, timing=timing)
        self.driver = HydraulicsDriverNode(
            context=context, parameter_overrides=config, steady_clock=lambda: self.sim.controller.time
        )
        if configure:
            self.driver.configure_or_raise()
        self.probe = __import__("rclpy").create_node("probe", context=context)
        self.executor = SingleThreadedExecutor(context=context)
        for node in (self.sim, self.driver, self.probe):
            self.executor.add_node(node)
        self.joint_states: list[JointState] = []
        self.cylinder_states: list[CylinderStates] = []
        self.diagnostics: list[DiagnosticArray] = []
        self.probe.create_subscription(JointState, "joint_states", self.joint_states.append, 10)
        self.probe.create_subscription(CylinderStates, "cylinder_states", self.cylinder_states.append, 10)
        self.probe.create_subscription(DiagnosticArray, "diagnostics", self.diagnostics.append, 50)
        self.commands = self.probe.create_publisher(JointCommand, "joint_commands", 10)
        self.clients = {
            "enable": self.probe.create_client(SetBool, "enable"),
            "estop": self.probe.create_client(Trigger, "estop"),
            "reset_faults": self.probe.create_client(Trigger, "reset_faults"),
        }
        self.lifecycle = LifecycleClient(self.probe, "/hydraulics_driver")
        self.status: list[DriverStatus] = []
        reliable = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
        self.probe.create_subscription(DriverStatus, "driver_status", self.status.append, reliable)
        self.clients["suction"] = self.probe.create_client(SetBool, "suction")
        self.target: np.ndarray | None = None
        self.joint_names = list(load_robot_config(default_config_path()).joint_names)
        self.stamp_offset = 0.0  # [s] added to the commands' stamps
        self.command_timer = self.probe.create_timer(0.01, self._publish_command)
        self.sniffer = Sniffer()
        self.sniffer.index_of = {name: k for k, name in enumerate(channels)}
        self.sniff_buses = [can.Bus(interface="virtual", channel=name) for name in channels]
        for name, bus in zip(channels, self.sniff_buses):
            bus.channel_info = name
        self.notifiers = [
            can.Notifier(bus, [self._tagger(name)], timeout=0.05) for name, bus in zip(channels, self.sniff_buses)
        ]

    def _tagger(self, name):
        sniffer = self.sniffer

        class Tag(can.Listener):
            def on_message_received(self, msg):
                msg.channel = name
                sniffer.on_message_received(msg)

        return Tag()

    def _publish_command(self) -> None:
        if self.target is None:
            return
        msg = JointCommand()
        stamp = self.probe.get_clock().now() + Duration(nanoseconds=round(self.stamp_offset * 1e9))
        msg.header.stamp = stamp.to_msg()
        msg.name = self.joint_names
        msg.position = self.target.tolist()
        msg.velocity = [0.0] * 24
        msg.effort = [0.0] * 24
        self.commands.publish(msg)

    def spin(self, seconds: float, until=None) -> bool:
        return spin_until(self.executor, until or (lambda: False), seconds)

    def call(self, service: str, request):
        client = self.clients[service]
        assert client.wait_for_service(timeout_sec=5.0)
        future = client.call_async(request)
        assert spin_until(self.executor, future.done, 5.0)
        return future.result()

    def transition(self, name: str) -> bool:
        """A lifecycle transition over DDS, as `ros2 lifecycle set`; whether it succeeded."""
        assert self.spin(5.0, self.lifecycle.is_ready)
        future = self.lifecycle.change_state(name)
        assert spin_until(self.executor, future.done, 5.0)
        return future.result().success

    def lifecycle_state(self) -> str:
        future = self.lifecycle.get_state()
        assert spin_until(self.executor, future.done, 5.0)
        return future.result().current_state.label

    def state(self) -> str:
        return self.driver.core.machine.label

    def measured(self) -> np.ndarray:
        return np.array(self.joint_states[-1].position)

    def enable_and_follow(self) -> None:
        assert self.spin(3.0, lambda: len(self.joint_states) > 0), "no joint_states from the feedback"
        self.target = self.measured()
        assert self.transition("activate"), self.driver.core.machine.faults
        assert self.spin(3.0, lambda: self.state() == "ENABLED/ACTIVE"), (self.state(), self.driver.core.machine.faults)

    def last_diagnostic(self, name: str):
        for array in reversed(self.diagnostics):
            for status in array.status:
                if status.name == name:
                    return status
        return None

    def close(self) -> None:
        for notifier in self.notifiers:
            notifier.stop()
        for bus in self.sniff_buses:
            bus.shutdown()
        self.executor.shutdown()
        for node in (self.probe, self.driver, self.sim):
            node.destroy_node()


@pytest.fixture
def machine(ros_context, channel_names):
    machines = []

    def make(**parameters) -> Machine:
        machines.append(Machine(ros_context, channel_names, **parameters))
        return machines[-1]

    yield make
    for m in machines:
        m.close()


def _decode(machine: Machine, frame_id: int, data: bytes):
    return machine.driver.core.codec.decode(frame_id, data)


def test_commands_reach_the_bus_and_states_converge(machine, robot) -> None:
    m = machine()
    m.enable_and_follow()
    target = m.measured() + np.where(np.arange(24) % 2 == 0, 0.03, -0.03)
    m.target = target
    start = time.time()
    m.spin(3.0)
    assert m.state() == "ENABLED/ACTIVE", (m.driver.core.stats, m.driver.core.last_rejection)
    # The set-point frames on the bus carry the geometry's extensions for the commanded angles.
    setpoints = {fid: _decode(m, fid, data) for _, _, fid, data in m.sniffer.since(start + 0.5) if 0x200 <= fid < 0x21E}
    assert len(setpoints) == 30
    for i, spec in enumerate(robot.cylinders):
        geometry = CylinderGeometry(spec, robot.joint(spec.joint))
        expected = geometry.extension(target[robot.joint_names.index(spec.joint)])
        assert setpoints[0x200 + i].signals["position"] == pytest.approx(expected, abs=1e-5), spec.name
    # ... and the frames travel on the cylinder's channel of the layout.
    channel_of = {fid: ch for _, ch, fid, _ in m.sniffer.since(start) if 0x200 <= fid < 0x21E}
    assert channel_of[0x200 + robot.cylinder_names.index("leg2_femur_cyl")] == 0
    assert channel_of[0x200 + robot.cylinder_names.index("leg1_femur_cyl")] == 1
    assert channel_of[0x200 + robot.cylinder_names.index("manip_2_p")] == 2
    np.testing.assert_allclose(m.measured(), target, atol=3e-3)
    cylinders = m.cylinder_states[-1].cylinders
    assert [c.name for c in cylinders] == list(robot.cylinder_names)
    for c, spec in zip(cylinders, robot.cylinders):
        assert c.force == pytest.approx(c.pressure_a * spec.cap_area - c.pressure_b * spec.annulus_area, rel=1e-9)
        assert c.state == c.STATE_ACTIVE and c.length == pytest.approx(c.extension + spec.retracted_length)
    state = m.last_diagnostic("hydraulics_driver: state")
    assert state.level == b"\x00" and state.message == "ENABLED/ACTIVE"


def test_watchdog_holds_and_estop_goes_out_within_one_period(machine) -> None:
    m = machine(command_timeout=WATCHDOG_TIMEOUT)
    m.enable_and_follow()
    m.target = None
    assert m.spin(5.0, lambda: m.state() == "ENABLED/HOLD")
    # Never before the timeout; after it, within the control timer's period plus the latency of one
    # shared executor thread on a loaded CI machine (the fake-clock core test bounds it exactly).
    silence = m.driver.core.watchdog_tripped_at - m.driver.core.last_command_time
    assert WATCHDOG_TIMEOUT <= silence < WATCHDOG_TIMEOUT + 0.2
    assert m.driver.core.stats["watchdog_trips"] == 1
    m.spin(0.1)
    quiet = time.time()
    m.spin(0.2)
    assert not [f for f in m.sniffer.since(quiet) if 0x200 <= f[2] < 0x21E], "set-points while holding"
    status = m.last_diagnostic("hydraulics_driver: state")
    assert status.message == "ENABLED/HOLD" and status.level == b"\x01"
    requested = time.time()
    response = m.call("estop", Trigger.Request())
    answered = time.time()
    assert response.success

    def estops():  # the sniffer's notifier threads deliver them a moment later on a loaded machine
        return [f for f in m.sniffer.since(requested) if f[2] == 0x010]

    assert m.spin(2.0, lambda: len({f[1] for f in estops()}) == 3), "an e-stop frame on every channel"
    estops = estops()
    # Sent within the service call, before its answer (the core test bounds it in time, on a fake clock).
    assert m.driver.estop_received_at <= min(f[0] for f in estops[:3])
    assert max(f[0] for f in estops[:3]) <= answered
    assert m.spin(1.0, lambda: m.state() == "ESTOP")


@pytest.mark.parametrize(
    ("inject", "expected"),
    [
        (lambda c: setattr(c.faults, "heartbeat_loss", True), "controller heartbeat lost"),
        (lambda c: setattr(c.faults, "corrupt_checksum", True), "checksum error"),
        (lambda c: setattr(c.faults, "freeze_feedback_counter", True), "stale feedback"),
        (lambda c: c.inject_axis_fault(25), "EMCY from manip_2_p"),
    ],
    ids=["heartbeat_loss", "checksum", "stale", "axis_fault"],
)
def test_fault_injection_is_reported_and_needs_a_reset(machine, inject, expected) -> None:
    m = machine()
    m.enable_and_follow()
    inject(m.sim.controller)
    assert m.spin(2.0, lambda: m.state() == "FAULT")
    assert m.spin(1.0, lambda: expected in (m.last_diagnostic("hydraulics_driver: state") or DiagnosticArray()).message)
    assert m.last_diagnostic("hydraulics_driver: state").level == b"\x02"
    m.sim.controller.faults.__init__()
    m.spin(0.3)
    assert m.state() == "FAULT", "faults latch"
    assert not m.call("enable", SetBool.Request(data=True)).success
    assert m.call("reset_faults", Trigger.Request()).success
    assert m.state() == "DISABLED"
    m.spin(0.3)
    m.target = m.measured()
    assert m.call("enable", SetBool.Request(data=True)).success
    seen = []
    assert m.spin(3.0, lambda: seen.append(m.state()) or m.state() == "ENABLED/ACTIVE"), m.driver.core.machine.faults
    assert "ENABLED/HOLD" in seen and seen.index("ENABLED/HOLD") < seen.index("ENABLED/ACTIVE")


def test_malformed_frames_and_bad_commands_leave_the_node_running(machine, channel_names, codec) -> None:
    m = machine()
    m.enable_and_follow()
    rogue = can.Bus(interface="virtual", channel=channel_names[0])
    try:
        rogue.send(can.Message(arbitration_id=0x555, data=b"\x01", is_extended_id=False))
        rogue.send(can.Message(arbitration_id=0x300, data=b"\x01\x02\x03", is_extended_id=False))
        rogue.send(can.Message(arbitration_id=0x7FF, data=b"", is_extended_id=False))
        rogue.send(can.Message(arbitration_id=0x12345, data=b"\x00" * 8, is_extended_id=True))
    finally:
        rogue.shutdown()
    for names, position in (
        (["leg1_coxa"], [0.0]),
        (list(m.driver.core.robot.joint_names), [float("nan")] * 24),
        (list(m.driver.core.robot.joint_names), [0.0] * 23),
    ):
        msg = JointCommand()
        msg.header.stamp = m.probe.get_clock().now().to_msg()
        msg.name, msg.position = names, position
        rejected = m.driver.core.stats["rejected_commands"]
        for _ in range(20):  # depth 1: the regular stream may overwrite one before the driver takes it
            m.commands.publish(msg)
            if m.spin(0.2, lambda rejected=rejected: m.driver.core.stats["rejected_commands"] > rejected):
                break
    count = len(m.joint_states)
    assert m.spin(5.0, lambda: len(m.joint_states) > count + 20), "still publishing"
    assert m.state() == "ENABLED/ACTIVE"
    stats = m.driver.core.channel_stats[0]
    assert stats["unknown_ids"] >= 3 and stats["malformed"] >= 1
    assert m.driver.core.stats["rejected_commands"] == 3
    can_status = m.last_diagnostic("hydraulics_driver: can legs_left")
    values = {kv.key: kv.value for kv in can_status.values}
    assert int(values["unknown_ids"]) >= 3


def test_bus_errors_fault_and_the_bus_is_reopened(machine) -> None:
    m = machine(reopen_backoff_initial=0.05)
    m.enable_and_follow()
    channel = m.driver.buses.channels[2]

    def broken(*args, **kwargs):
        raise can.CanOperationError("bus-off (injected)")

    channel.bus.send = broken
    assert m.spin(2.0, lambda: m.state() == "FAULT")
    assert any(f.key == (FaultKind.BUS_ERROR, "arm") for f in m.driver.core.machine.faults)
    assert m.spin(2.0, lambda: m.driver.core.channel_stats[2]["reopens"] >= 1)
    assert m.driver.buses.channels[2].is_open
    assert m.call("reset_faults", Trigger.Request()).success
    m.spin(0.3)
    m.target = m.measured()
    assert m.call("enable", SetBool.Request(data=True)).success
    assert m.spin(3.0, lambda: m.state() == "ENABLED/ACTIVE"), m.driver.core.machine.faults


def test_can_traffic_is_logged(machine, tmp_path) -> None:
    log = tmp_path / "can.asc"
    m = machine(can_log_file=str(log))
    m.enable_and_follow()
    m.spin(0.3)
    m.driver.buses.close()
    frames = list(can.ASCReader(str(log)))
    ids = {f.arbitration_id for f in frames}
    assert {0x100, 0x700, 0x200, 0x300} <= ids  # control and heartbeat, set-points and feedback
    assert {f.is_rx for f in frames} == {True, False}


@pytest.mark.parametrize("offset", [-1.0, 1.0, -1000.0, 1000.0], ids=["stale", "future", "very_old", "far_future"])
def test_commands_with_stale_or_future_stamps_are_rejected(machine, offset) -> None:
    m = machine(command_timeout=WATCHDOG_TIMEOUT)
    m.enable_and_follow()
    m.stamp_offset = offset
    assert m.spin(2.0, lambda: m.state() == "ENABLED/HOLD"), "the watchdog holds: no command is accepted"
    rejected = m.driver.core.stats["stale_commands"]
    assert m.spin(2.0, lambda: m.driver.core.stats["stale_commands"] >= rejected + 10)
    assert m.driver.core.stats["stale_commands"] == m.driver.core.stats["rejected_commands"]
    assert m.spin(2.0, lambda: int(_values(m, "hydraulics_driver: state").get("stale_commands", 0)) > 0)
    m.stamp_offset = 0.0
    m.spin(0.3)
    assert m.state() == "ENABLED/HOLD", ("fresh commands alone do not resume", m.driver.core.machine.faults)
    assert m.call("enable", SetBool.Request(data=True)).success
    assert m.spin(3.0, lambda: m.state() == "ENABLED/ACTIVE")


def _values(m: Machine, name: str) -> dict[str, str]:
    status = m.last_diagnostic(name)
    return {kv.key: kv.value for kv in status.values} if status is not None else {}


def test_resume_after_a_watchdog_hold_needs_an_enable_and_driver_status_says_so(machine) -> None:
    m = machine(command_timeout=WATCHDOG_TIMEOUT)
    m.enable_and_follow()
    assert m.spin(2.0, lambda: m.status and m.status[-1].active and not m.status[-1].enable_required)
    target = m.target
    m.target = None
    assert m.spin(5.0, lambda: m.state() == "ENABLED/HOLD")
    m.target = target
    assert m.spin(2.0, lambda: m.status and m.status[-1].enable_required and not m.status[-1].active)
    m.spin(0.5)
    assert m.state() == "ENABLED/HOLD"
    status = m.status[-1]
    assert status.state == DriverStatus.STATE_ENABLED and list(status.channels) == ["legs_left", "legs_right", "arm"]
    assert len(status.controller_states) == 3 and not status.faults
    assert m.call("enable", SetBool.Request(data=True)).success
    assert m.spin(3.0, lambda: m.state() == "ENABLED/ACTIVE")
    assert m.spin(2.0, lambda: m.status[-1].active and not m.status[-1].enable_required)


def test_suction_service_and_gripper_status(machine) -> None:
    m = machine()
    m.enable_and_follow()
    m.sim.controller.gripper.panel_present = True  # a panel on the simulated controller's cup
    on = m.call("suction", SetBool.Request(data=True))
    assert on.success, on.message
    assert m.spin(
        3.0,
        lambda: m.status and m.status[-1].gripper.suction_commanded and m.status[-1].gripper.suction_on,
    )
    assert m.spin(3.0, lambda: m.status[-1].gripper.holding), "the vacuum pumps down to hold the panel"
    gripper = m.status[-1].gripper
    assert gripper.panel_present and gripper.vacuum >= gripper.hold_threshold
    assert gripper.hold_threshold == 40000.0 and gripper.feedback_age < 0.5
    assert m.call("estop", Trigger.Request()).success
    off = m.call("suction", SetBool.Request(data=False))
    assert not off.success and "ESTOP" in off.message
    assert m.spin(2.0, lambda: m.status[-1].state == DriverStatus.STATE_ESTOP)
    m.spin(0.3)
    assert [(f.kind, f.source) for f in m.status[-1].faults] == [(FaultKind.ESTOP, "service")]
    assert m.status[-1].gripper.suction_commanded, "the e-stop leaves the suction on"


def test_services_answer_under_the_nodes_private_names_too(machine) -> None:
    m = machine()
    m.enable_and_follow()
    client = m.probe.create_client(SetBool, "/hydraulics_driver/enable")
    assert client.wait_for_service(timeout_sec=5.0)
    future = client.call_async(SetBool.Request(data=False))
    assert m.spin(5.0, future.done) and future.result().success
    assert m.spin(3.0, lambda: m.state() == "DISABLED"), "disable: STOPPING (HOLD), then DISABLED"
    future = client.call_async(SetBool.Request(data=True))
    assert m.spin(5.0, future.done) and future.result().success
    assert m.spin(3.0, lambda: m.state() == "ENABLED/ACTIVE")
    estop = m.probe.create_client(Trigger, "/hydraulics_driver/estop")
    assert estop.wait_for_service(timeout_sec=5.0)
    future = estop.call_async(Trigger.Request())
    assert m.spin(5.0, future.done) and future.result().success
    assert m.state() == "ESTOP"


def _driver_frames(m: Machine, since: float) -> list:
    """The PC's frames (control, set-points) seen on the bus since `since`."""
    return [f for f in m.sniffer.since(since) if f[2] == 0x100 or 0x200 <= f[2] < 0x21E]


def test_the_lifecycle_configures_activates_deactivates_and_cleans_up(machine) -> None:
    """Over DDS, as `ros2 lifecycle set` does: nothing on the bus until configured; states but no
    motion while inactive; activate enables, deactivate holds, cleanup closes the buses."""
    m = machine(configure=False)
    assert m.lifecycle_state() == "unconfigured"
    start = time.time()
    m.spin(0.5)
    assert not m.joint_states and not _driver_frames(m, start), "nothing published or sent unconfigured"

    assert m.transition("configure")
    assert m.lifecycle_state() == "inactive"
    assert m.spin(3.0, lambda: len(m.joint_states) > 0), "inactive: the feedback is published"
    m.target = m.measured()
    m.spin(0.5)
    assert m.state() == "DISABLED" and m.driver.core.stats["commands_while_inactive"] > 0
    refused = m.call("enable", SetBool.Request(data=True))
    assert not refused.success and "inactive" in refused.message
    params = m.driver.set_parameters([rclpy.parameter.Parameter("command_timeout", value=0.4)])
    assert not params[0].successful, "parameters are read at configure"

    assert m.transition("activate")
    assert m.spin(3.0, lambda: m.state() == "ENABLED/ACTIVE"), m.driver.core.machine.faults
    moving = time.time()
    assert m.spin(1.0, lambda: any(0x200 <= f[2] < 0x21E for f in m.sniffer.since(moving)))

    assert m.transition("deactivate")
    assert m.lifecycle_state() == "inactive" and m.state() == "ENABLED/HOLD"
    assert m.driver.core.machine.enable_required
    m.spin(0.2)
    held = time.time()
    m.spin(0.5)
    assert not [f for f in m.sniffer.since(held) if 0x200 <= f[2] < 0x21E], "no set-points while inactive"
    assert m.state() == "ENABLED/HOLD", "fresh commands do not resume an inactive driver"
    assert m.transition("activate"), "activate resumes from the hold"
    assert m.spin(3.0, lambda: m.state() == "ENABLED/ACTIVE")

    assert m.transition("deactivate") and m.transition("cleanup")
    assert m.lifecycle_state() == "unconfigured" and m.driver.core is None
    m.spin(0.2)
    closed = time.time()
    m.spin(0.5)
    assert not _driver_frames(m, closed), "the buses are closed"
    params = m.driver.set_parameters([rclpy.parameter.Parameter("command_timeout", value=0.4)])
    assert params[0].successful, "unconfigured: parameters can be set"
    assert m.transition("configure")
    assert m.driver.config.command_timeout == 0.4
    count = len(m.joint_states)
    assert m.spin(3.0, lambda: len(m.joint_states) > count), "configured again"

    assert m.transition("shutdown")
    assert m.lifecycle_state() == "finalized" and m.driver.core is None


def test_activate_is_refused_while_a_fault_is_latched(machine) -> None:
    m = machine()
    assert m.spin(3.0, lambda: len(m.joint_states) > 0)
    assert m.call("estop", Trigger.Request()).success
    assert not m.transition("activate")
    assert m.lifecycle_state() == "inactive" and m.state() == "ESTOP"
    assert m.call("reset_faults", Trigger.Request()).success
    m.target = m.measured()
    assert m.transition("activate")
    assert m.spin(3.0, lambda: m.state() == "ENABLED/ACTIVE"), m.driver.core.machine.faults


def test_a_bad_parameter_fails_configure_with_its_name(machine) -> None:
    m = machine(configure=False, setpoint_rate=-5.0)
    with pytest.raises(HydraulicsConfigError, match="setpoint_rate"):
        m.driver.configure_or_raise()
    assert m.lifecycle_state() == "unconfigured" and m.driver.core is None
