"""Issue 13, driver side, without ROS: typed faults (one per kind and source), the explicit resume,
command stamps and clamp warnings, and the vacuum gripper. The core looped with the simulated
controller on a fake clock."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from curtainbot_hydraulics.driver_state_machine import Cause, DriverState, DriverStateMachine
from curtainbot_hydraulics.episodes import ERROR, WARN
from curtainbot_hydraulics.exceptions import StaleCommandError
from curtainbot_hydraulics.faults import Fault, FaultKind
from curtainbot_hydraulics.protocol import EMCY_ID, GRIPPER_FEEDBACK_ID, AxisState, SuctionCommand

CHANNELS = ("legs_left", "legs_right", "arm")


def _fault_msg_constants() -> dict[str, int]:
    """KIND_* of curtainbot_msgs/msg/Fault.msg, read from the interface file."""
    from ament_index_python.packages import get_package_share_directory

    text = (Path(get_package_share_directory("curtainbot_msgs")) / "msg" / "Fault.msg").read_text()
    constants = {}
    for line in text.splitlines():
        line = line.split("#")[0].strip()
        if line.startswith("uint8 KIND_"):
            name, value = line.removeprefix("uint8 KIND_").split("=")
            constants[name.strip()] = int(value)
    return constants


def test_fault_kinds_are_the_messages_constants() -> None:
    assert {k.name: int(k) for k in FaultKind} == _fault_msg_constants()


def test_one_fault_per_kind_and_source_whatever_the_detail_or_time() -> None:
    m = DriverStateMachine(1.0, 0.1)
    assert m.raise_fault(Fault(FaultKind.HEARTBEAT_LOST, "arm", "0.101 s", 1.0), 1.0)
    assert not m.raise_fault(Fault(FaultKind.HEARTBEAT_LOST, "arm", "0.106 s", 1.005), 1.005)
    assert m.raise_fault(Fault(FaultKind.HEARTBEAT_LOST, "legs_left", "0.106 s", 1.005), 1.005)
    assert m.raise_fault(Fault(FaultKind.BOOT_TIMEOUT, "arm", "", 1.01), 1.01)
    assert [f.key for f in m.faults] == [
        (FaultKind.HEARTBEAT_LOST, "arm"),
        (FaultKind.HEARTBEAT_LOST, "legs_left"),
        (FaultKind.BOOT_TIMEOUT, "arm"),
    ]
    assert m.faults[0].detail == "0.101 s", "the first detail stays"


def test_transitions_carry_from_and_to_states() -> None:
    m = DriverStateMachine(1.0, 0.1)
    t = m.request_enable(0.0)
    assert (t.ok, t.from_state, t.to_state, t.cause) == (True, DriverState.DISABLED, DriverState.ENABLING, Cause.ENABLE)
    t = m.update(0.1, axes_holding=True, commands_fresh=False, activation_ok=False)
    assert (t.from_state, t.to_state, t.cause) == (DriverState.ENABLING, DriverState.ENABLED, Cause.HOLDING)
    t = m.update(0.2, axes_holding=True, commands_fresh=True, activation_ok=True)
    assert (t.from_active, t.to_active, t.cause) == (False, True, Cause.ACTIVATED)
    t = m.update(0.3, axes_holding=True, commands_fresh=False, activation_ok=True)
    assert (t.from_state, t.to_state, t.from_active, t.to_active, t.cause) == (
        DriverState.ENABLED,
        DriverState.ENABLED,
        True,
        False,
        Cause.WATCHDOG,
    )
    assert m.enable_required
    # Fresh commands near the measured position: still holding, however long.
    for k in range(100):
        assert m.update(0.4 + 0.005 * k, axes_holding=True, commands_fresh=True, activation_ok=True) is None
    assert m.label == "ENABLED/HOLD"
    t = m.request_enable(1.0)
    assert t.ok and t.cause == Cause.RESUME_ARMED and not m.enable_required
    assert m.update(1.0, axes_holding=True, commands_fresh=True, activation_ok=True).cause == Cause.ACTIVATED
    t = m.request_estop(Fault(FaultKind.ESTOP, "console"), 1.1)
    assert (t.from_state, t.to_state, t.from_active) == (DriverState.ENABLED, DriverState.ESTOP, True)
    assert m.enable_required and not m.request_enable(1.2).ok
    t = m.request_reset(1.3)
    assert (t.from_state, t.to_state, t.cause) == (DriverState.ESTOP, DriverState.DISABLED, Cause.RESET)
    assert m.enable_required and not m.faults


def test_heartbeat_loss_latches_one_fault_and_one_line_per_channel(closed_loop) -> None:
    loop = closed_loop()
    loop.enable()
    loop.core.events.clear()
    loop.sim.faults.heartbeat_loss = True  # the controllers' heartbeats stop on every channel
    loop.run(1.5)
    assert loop.core.machine.state == DriverState.FAULT
    assert [(f.kind, f.source) for f in loop.core.machine.faults] == [(FaultKind.HEARTBEAT_LOST, c) for c in CHANNELS]
    errors = [text for level, text in loop.core.events if level == ERROR]
    assert len(errors) == 3 and all("HEARTBEAT_LOST" in text for text in errors), errors
    assert len(loop.core.diagnostics(loop.t)[0].values["faults"]) < 600


def test_estop_fault_names_its_requester(closed_loop) -> None:
    loop = closed_loop()
    loop.enable()
    loop.deliver(loop.core.request_estop(loop.t, "console")[1])
    loop.deliver(loop.core.request_estop(loop.t, "console")[1])
    loop.run(0.3)  # the axes go to FAULT and acknowledge with EMCY ESTOP: consequences, not new faults
    assert all(s == 5 for s in loop.sim.axis_states())
    assert [(f.kind, f.source) for f in loop.core.machine.faults] == [(FaultKind.ESTOP, "console")]


def test_first_enable_activates_and_a_watchdog_hold_needs_an_enable(closed_loop) -> None:
    loop = closed_loop()
    loop.enable()  # operator enables at start, commands stream: ACTIVE as before
    assert not loop.core.machine.enable_required
    command = loop.command
    loop.command = None
    assert loop.run(0.1, lambda: loop.core.machine.label == "ENABLED/HOLD")
    loop.command = command
    loop.run(1.0)
    assert loop.core.machine.label == "ENABLED/HOLD" and loop.core.machine.enable_required
    refusals = [t for _, t in loop.core.events if "activation refused" in t]
    assert not refusals, "nothing is refused: activation is simply not armed"
    loop.deliver(loop.core.request_enable(loop.t)[1])
    assert loop.run(0.1, lambda: loop.core.machine.label == "ENABLED/ACTIVE")


def test_a_requested_hold_keeps_the_loads_and_resumes_only_on_an_enable(closed_loop) -> None:
    """The node's deactivate: HOLD from ACTIVE latches each axis's force feed-forward on the controller."""
    loop = closed_loop()
    loop.enable()
    names, q, qd, _ = loop.command(loop.t)
    tau = np.linspace(-400.0, 400.0, 24)  # [N m] a load on every joint
    loop.command = lambda t: (names, q, qd, tau)
    loop.run(0.1)
    carried = loop.sim.force_ff.copy()
    assert np.all(np.abs(carried[np.abs(carried) > 0]) > 1.0) and np.count_nonzero(carried) >= 20
    result, frames = loop.core.request_hold(loop.t)
    assert (result.ok, result.cause, result.from_active, result.to_active) == (True, Cause.HOLD, True, False)
    loop.deliver(frames)
    loop.run(0.5)  # fresh commands go on
    assert loop.core.machine.label == "ENABLED/HOLD" and loop.core.machine.enable_required
    assert all(s == AxisState.HOLD for s in loop.sim.axis_states())
    np.testing.assert_array_equal(loop.sim.hold_force, carried)
    assert loop.core.request_hold(loop.t)[0].cause == Cause.REQUEST, "a second hold changes nothing"
    loop.deliver(loop.core.request_enable(loop.t)[1])
    assert loop.run(0.1, lambda: loop.core.machine.label == "ENABLED/ACTIVE")


def test_activation_refused_is_never_reported_while_active(closed_loop) -> None:
    loop = closed_loop()
    loop.enable()
    loop.run(0.5)
    assert loop.core.machine.active and loop.core.stats["activation_refused"] == 0
    assert not [t for _, t in loop.core.events if "activation refused" in t]


def test_stale_and_future_commands_are_rejected_once_per_episode(closed_loop, robot) -> None:
    loop = closed_loop()
    loop.enable()
    core = loop.core
    names, q = list(robot.joint_names), core.joint_feedback().position
    before = core.scheduler.latest
    core.events.clear()
    for age in (0.021, 0.5, 1000.0, -0.0051, -1000.0, float("nan")):
        with pytest.raises(StaleCommandError):
            core.handle_command(names, q, [], [], loop.t, age)
    assert core.scheduler.latest is before
    assert core.stats["stale_commands"] == 6 and core.stats["rejected_commands"] == 6
    core.handle_command(names, q, [], [], loop.t, 0.0199)
    core.handle_command(names, q, [], [], loop.t, -0.0049)
    lines = [(level, text) for level, text in core.events if "joint_commands" in text]
    assert [level for level, _ in lines] == [WARN, 0], lines
    assert core.diagnostics(loop.t)[0].values["stale_commands"] == "6"


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(age=st.floats(-0.05, 0.05, allow_nan=False))
def test_a_command_is_accepted_exactly_inside_the_stamp_window(driver_core, robot, nominal_q, age) -> None:
    config = driver_core.config
    inside = -config.max_command_future <= age <= config.max_command_age
    stale = driver_core.stats["stale_commands"]
    try:
        driver_core.handle_command(list(robot.joint_names), nominal_q, [], [], 0.0, age)
        accepted = True
    except StaleCommandError:
        accepted = False
    assert accepted == inside
    assert driver_core.stats["stale_commands"] == stale + (not inside)


@pytest.fixture
def driver_core(closed_loop):
    return closed_loop().core


def test_a_large_clamp_warns_once_per_episode(closed_loop, robot) -> None:
    loop = closed_loop()
    loop.enable()
    core = loop.core
    names, q = list(robot.joint_names), core.joint_feedback().position
    core.events.clear()
    arm_2 = robot.joint_names.index("arm_2")
    far = q.copy()
    far[arm_2] = robot.joints[arm_2].upper + 0.1  # 16 mm beyond the stroke less cushion
    for _ in range(5):
        core.handle_command(names, far, [], [], loop.t)
    assert core.largest_clamp > core.config.clamp_warning_margin
    limits = core.diagnostics(loop.t)[1]
    assert limits.level == WARN and float(limits.values["largest_extension_clamp_m"]) > 0.005
    core.handle_command(names, q, [], [], loop.t)
    lines = [(level, text) for level, text in core.events if "clamp" in text or "stroke" in text]
    assert [level for level, _ in lines] == [WARN, 0], lines
    assert core.stats["large_clamps"] == 5


# The vacuum gripper ------------------------------------------------------------------------


def _gripper_frames(loop, since: float = 0.0):
    return [(t, f) for t, f in loop.sent if f.name == "PC_Gripper" and t >= since]


def _suction(loop, frame) -> int:
    return int(loop.core.codec.decode(frame.frame_id, frame.data).signals["suction"])


def _hold_panel(loop) -> None:
    """A panel seated on the simulated controller's cup, the suction on and the vacuum pumped down to
    near the supply vacuum (0.83 s: 75 of 80 kPa), as the driver's status shows it."""
    gripper = loop.sim.gripper
    gripper.panel_present = True
    result, frames = loop.core.request_suction(True, loop.t)
    assert result.ok, result.reason
    loop.deliver(frames)
    assert loop.run(2.0, lambda: loop.core.gripper.vacuum >= 0.94 * gripper.p.supply_vacuum), loop.core.gripper.vacuum
    status = loop.core.status(loop.t).gripper
    assert status.holding and status.suction_on and status.panel_present and not loop.core.machine.faults


def test_gripper_frames_go_out_on_the_manipulators_channel_every_20_ms(closed_loop) -> None:
    loop = closed_loop()
    loop.enable()
    arm = loop.core.layout.channels.index(next(c for c in loop.core.layout.channels if c.name == "arm"))
    assert loop.core.gripper.channel == arm
    _hold_panel(loop)
    since = loop.t
    loop.run(0.2)
    frames = _gripper_frames(loop, since)
    assert {f.channel for _, f in frames} == {arm}
    assert 9 <= len(frames) <= 11 and all(_suction(loop, f) == SuctionCommand.ON for _, f in frames)
    assert loop.sim.stats["gripper_commands"] >= 9 and loop.sim.stats["gripper_refused"] == 0, "the controller obeys"


def test_suction_off_only_while_active_and_never_sent_otherwise(closed_loop) -> None:
    loop = closed_loop()
    loop.run(0.1)
    result, _ = loop.core.request_suction(True, loop.t)
    assert not result.ok and "DISABLED" in result.reason
    loop.enable()
    _hold_panel(loop)
    loop.deliver(loop.core.request_estop(loop.t, "console")[1])
    result, frames = loop.core.request_suction(False, loop.t)
    assert not result.ok and "ESTOP" in result.reason
    assert all(_suction(loop, f) == SuctionCommand.ON for f in frames)
    loop.run(0.2)
    loop.deliver(loop.core.request_reset(loop.t)[1])
    result, _ = loop.core.request_suction(False, loop.t)
    assert not result.ok and "DISABLED" in result.reason
    loop.run(0.2)
    assert all(_suction(loop, f) == SuctionCommand.ON for _, f in _gripper_frames(loop)), "e-stop, reset: still ON"
    assert loop.core.status(loop.t).gripper.holding, "the controller kept the panel through e-stop and reset"
    loop.hold_still()
    loop.deliver(loop.core.request_enable(loop.t)[1])
    assert loop.run(1.0, lambda: loop.core.machine.active)
    held = loop.core.gripper.request(False, DriverState.ENABLED, False, True, loop.t)
    assert not held.ok and "ENABLED/HOLD" in held.reason, "a holding machine never lets go"
    early = loop.core.gripper.request(False, DriverState.ENABLED, True, False, loop.t)
    assert not early.ok and "ACTIVE" in early.reason, "not before the controller's axes are ACTIVE (it would refuse)"
    arm_axes = loop.sim.channel_of == loop.core.gripper.channel
    assert loop.run(0.1, lambda: all(loop.core.monitor.axis_state[arm_axes] == AxisState.ACTIVE))
    result, frames = loop.core.request_suction(False, loop.t)
    assert result.ok and [_suction(loop, f) for f in frames] == [SuctionCommand.OFF], "at once on the change"
    loop.deliver(frames)
    assert loop.run(0.05, lambda: not loop.core.status(loop.t).gripper.suction_on), "the controller vents the cup"
    assert loop.sim.stats["gripper_refused"] == 0 and not loop.core.machine.faults


def test_vacuum_below_the_threshold_is_one_vacuum_lost_fault(closed_loop) -> None:
    # The driver's own threshold above the controller's alarm (40 kPa): its own check acts first.
    loop = closed_loop(vacuum_hold_threshold=60e3)
    threshold = loop.core.config.vacuum_hold_threshold
    loop.enable()
    _hold_panel(loop)
    assert loop.core.status(loop.t).gripper.holding
    loop.sim.inject_vacuum_leak()  # equilibrium 20 kPa, time constant 75 ms
    assert loop.run(0.5, lambda: loop.sim.gripper.vacuum < threshold - 100.0), "the leak lowers the vacuum"
    assert loop.run(0.011, lambda: loop.core.machine.state == DriverState.FAULT), "within one feedback period"
    assert not loop.sim.gripper.vacuum_alarm, "the driver's threshold, not the controller's alarm"
    loop.run(0.3)
    assert [(f.kind, f.source) for f in loop.core.machine.faults] == [(FaultKind.VACUUM_LOST, "gripper")]
    assert all(_suction(loop, f) == SuctionCommand.ON for _, f in _gripper_frames(loop)), "the fault keeps it ON"
    assert loop.sim.gripper.suction_on


def test_no_vacuum_fault_while_the_vacuum_builds_up(closed_loop) -> None:
    loop = closed_loop()
    threshold = loop.core.config.vacuum_hold_threshold
    loop.enable()
    gripper = loop.sim.gripper
    # A slow pump-down (a large cup): 40 kPa after 0.69 s, within vacuum_build_time (1 s).
    gripper.p = replace(gripper.p, pump_down_tau=1.0)
    gripper.panel_present = True
    loop.deliver(loop.core.request_suction(True, loop.t)[1])
    building = []  # the vacuum the driver saw with the suction on and the panel present

    def sample() -> bool:
        if loop.core.gripper.suction_on and loop.core.gripper.panel_present:
            building.append(loop.core.gripper.vacuum)
        return False

    loop.run(0.5, sample)
    assert loop.core.machine.active and not loop.core.machine.faults
    assert len(building) >= 50 and 0.0 < max(building) < threshold, "0.5 s of a vacuum still building up"
    assert loop.run(0.5, lambda: loop.core.status(loop.t).gripper.holding), "the vacuum reaches the threshold"
    assert loop.core.machine.active
    loop.sim.inject_vacuum_leak()
    assert loop.run(0.1, lambda: loop.core.machine.state == DriverState.FAULT)
    assert [f.key for f in loop.core.machine.faults] == [(FaultKind.VACUUM_LOST, "gripper")]


@pytest.mark.parametrize("path", ["alarm bit and EMCY", "alarm bit alone"])
def test_the_controllers_vacuum_alarm_is_a_fault(closed_loop, path: str) -> None:
    # The driver's own threshold below the leak's equilibrium (20 kPa): only the controller's alarm can act.
    loop = closed_loop(vacuum_hold_threshold=10e3)
    loop.enable()
    _hold_panel(loop)
    if path == "alarm bit alone":
        loop.lost_ids = {EMCY_ID}  # MC_Gripper's vacuum_alarm is enough without the EMCY VACUUM_LOW
    loop.sim.inject_vacuum_leak()
    assert loop.run(0.3, lambda: loop.core.machine.state == DriverState.FAULT)
    assert loop.sim.gripper.vacuum_alarm and loop.core.gripper.vacuum > loop.core.config.vacuum_hold_threshold
    assert loop.core.machine.faults[0].key == (FaultKind.VACUUM_LOST, "gripper")
    loop.run(0.3)
    assert [f.key for f in loop.core.machine.faults] == [(FaultKind.VACUUM_LOST, "gripper")], "alarm and EMCY: one"


def test_gripper_feedback_missing_is_one_fault(closed_loop) -> None:
    loop = closed_loop()
    loop.enable()
    assert loop.core.status(loop.t).gripper.feedback_age < 0.02, "the controller reports its gripper"
    loop.lost_ids = {GRIPPER_FEEDBACK_ID}  # MC_Gripper stops; the controller's heartbeat goes on
    loop.run(0.5)
    assert [(f.kind, f.source) for f in loop.core.machine.faults] == [(FaultKind.GRIPPER_FEEDBACK, "gripper")]
    result, _ = loop.core.request_suction(True, loop.t)
    assert not result.ok and "feedback" in result.reason


def test_status_is_plain_data(closed_loop) -> None:
    loop = closed_loop()
    loop.enable()
    status = loop.core.status(loop.t)
    assert (status.state, status.active, status.enable_required) == (DriverState.ENABLED, True, False)
    assert status.channels == CHANNELS and len(status.controller_states) == 3
    assert status.gripper.hold_threshold == loop.core.config.vacuum_hold_threshold
