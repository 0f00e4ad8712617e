"""The driver's safety logic, looped with the simulated controller on a fake clock (no ROS, no bus)."""

from __future__ import annotations

import numpy as np
import pytest

from curtainbot_hydraulics.driver_state_machine import DriverState
from curtainbot_hydraulics.exceptions import CommandRejectedError
from curtainbot_hydraulics.faults import FaultKind
from curtainbot_hydraulics.protocol import AxisState, DeviceCommand, FaultCode


def _state(loop) -> str:
    return loop.core.machine.label


def _frames(loop, name: str, since: float = 0.0):
    return [(t, f) for t, f in loop.sent if f.name.startswith(name) and t >= since]


def _decoded(loop, frame):
    return loop.core.codec.decode(frame.frame_id, frame.data).signals


def test_boot_enable_hold_then_active(closed_loop) -> None:
    loop = closed_loop()
    assert loop.run(0.2, loop.core.has_complete_feedback)
    assert _state(loop) == "DISABLED" and not _frames(loop, "PC_Setpoint")
    loop.hold_still()
    loop.run(0.1)
    assert not _frames(loop, "PC_Setpoint"), "no set-points while disabled"
    result, frames = loop.core.request_enable(loop.t)
    loop.deliver(frames)
    assert result.ok and _state(loop) == "ENABLING"
    assert _decoded(loop, frames[0])["command"] == DeviceCommand.HOLD
    assert loop.run(0.5, lambda: loop.core.machine.state == DriverState.ENABLED)
    assert loop.run(0.5, lambda: _state(loop) == "ENABLED/ACTIVE")
    assert loop.run(0.5, lambda: all(s == AxisState.ACTIVE for s in loop.sim.axis_states()))
    first_setpoint = _frames(loop, "PC_Setpoint")[0][0]
    holds = [t for t, f in _frames(loop, "PC_Control") if _decoded(loop, f)["command"] == DeviceCommand.HOLD]
    assert holds and holds[0] < first_setpoint, "HOLD before any motion"


def test_commands_move_the_cylinders_and_feedback_converges(closed_loop, robot) -> None:
    loop = closed_loop()
    loop.enable()
    start = loop.core.joint_feedback().position
    target = start + np.where(np.arange(24) % 2 == 0, 0.04, -0.04)
    names = list(robot.joint_names)
    loop.command = lambda t: (
        names,
        start + np.clip(t - 1.2, 0, 0.5) / 0.5 * (target - start),
        np.zeros(24),
        np.zeros(24),
    )
    loop.run(2.0)
    feedback = loop.core.joint_feedback()
    np.testing.assert_allclose(feedback.position, target, atol=2e-3)
    assert _state(loop) == "ENABLED/ACTIVE" and not loop.core.machine.faults
    # The last set-point frames carry the geometry's extensions for the target.
    expected = loop.core.mapping.compute_setpoints(target, np.zeros(24), np.zeros(24)).extension
    last = {f.frame_id: _decoded(loop, f) for _, f in _frames(loop, "PC_Setpoint")[-30:]}
    for i in range(30):
        assert last[0x200 + i]["position"] == pytest.approx(expected[i], abs=1e-5)


def test_watchdog_holds_within_the_timeout(closed_loop) -> None:
    loop = closed_loop()
    loop.enable()
    command = loop.command
    loop.command = None
    stopped = loop.t
    assert loop.run(0.1, lambda: _state(loop) == "ENABLED/HOLD")
    assert loop.t - stopped <= loop.core.config.effective_command_timeout + 2 * loop.dt
    assert loop.core.stats["watchdog_trips"] == 1
    silence = loop.core.watchdog_tripped_at - loop.core.last_command_time
    timeout = loop.core.config.effective_command_timeout
    assert timeout <= silence <= timeout + 2 * loop.dt
    assert not _frames(loop, "PC_Setpoint", since=loop.t)
    assert loop.run(0.2, lambda: all(s == AxisState.HOLD for s in loop.sim.axis_states()))
    loop.run(0.1)
    assert not _frames(loop, "PC_Setpoint", since=loop.t - 0.09), "no set-points while holding"
    loop.command = command  # fresh commands alone never resume motion (CiA 408: an operator enable)
    loop.run(0.3)
    assert _state(loop) == "ENABLED/HOLD" and loop.core.machine.enable_required
    assert not _frames(loop, "PC_Setpoint", since=loop.t - 0.29)
    result, frames = loop.core.request_enable(loop.t)
    assert result.ok and not loop.core.machine.enable_required
    loop.deliver(frames)
    assert loop.run(0.2, lambda: _state(loop) == "ENABLED/ACTIVE")


def test_activation_is_refused_far_from_the_measured_position(closed_loop, robot) -> None:
    loop = closed_loop()
    loop.run(0.1)
    q = loop.core.joint_feedback().position + 0.3
    loop.command = lambda t: (list(robot.joint_names), q, np.zeros(24), np.zeros(24))
    loop.deliver(loop.core.request_enable(loop.t)[1])
    loop.run(0.5)
    assert _state(loop) == "ENABLED/HOLD" and not _frames(loop, "PC_Setpoint")
    refusals = [text for _, text in loop.core.events if text.startswith("activation refused")]
    assert len(refusals) == 1, "one WARN per episode"
    assert loop.core.stats["activation_refused"] > 50


def test_estop_frame_goes_out_at_once_and_latches(closed_loop) -> None:
    loop = closed_loop()
    loop.enable()
    _, frames = loop.core.request_estop(loop.t)
    assert [f.name for f in frames][:3] == ["PC_EStop"] * 3  # every channel, in the same call
    loop.deliver(frames)
    assert loop.run(0.1, lambda: all(s == AxisState.FAULT for s in loop.sim.axis_states()))
    assert loop.core.machine.state == DriverState.ESTOP
    loop.run(0.1)
    assert not _frames(loop, "PC_Setpoint", since=loop.t - 0.09)
    assert len(_frames(loop, "PC_EStop", since=loop.t - 0.1)) >= 3 * 4  # repeated every 20 ms
    assert not loop.core.request_enable(loop.t)[0].ok
    _reset_and_reenable(loop)


def _reset_and_reenable(loop) -> None:
    result, frames = loop.core.request_reset(loop.t)
    assert result.ok
    loop.deliver(frames)
    assert _state(loop) == "DISABLED"
    assert loop.run(0.3, lambda: all(s == AxisState.DISABLED for s in loop.sim.axis_states()))
    loop.run(0.2)
    assert _state(loop) == "DISABLED", loop.core.machine.faults
    loop.hold_still()
    loop.deliver(loop.core.request_enable(loop.t)[1])
    assert loop.run(0.5, lambda: _state(loop) == "ENABLED/HOLD")
    assert loop.run(0.5, lambda: _state(loop) == "ENABLED/ACTIVE")


@pytest.mark.parametrize(
    ("inject", "expected"),
    [
        (lambda sim: setattr(sim.faults, "heartbeat_loss", True), (FaultKind.HEARTBEAT_LOST, None)),
        (lambda sim: setattr(sim.faults, "freeze_feedback_counter", True), (FaultKind.FEEDBACK_STALE, None)),
        (lambda sim: setattr(sim.faults, "corrupt_checksum", True), (FaultKind.CHECKSUM, None)),
        (lambda sim: setattr(sim.faults, "bus_off", True), (FaultKind.HEARTBEAT_LOST, None)),
        (lambda sim: sim.inject_axis_fault(7, FaultCode.POSITION_SENSOR), (FaultKind.EMCY, "leg3_femur_cyl")),
        (lambda sim: setattr(sim.faults, "delay", 0.15), (FaultKind.HEARTBEAT_LOST, None)),
    ],
    ids=["heartbeat_loss", "stale_counter", "checksum", "bus_off", "axis_fault", "delay"],
)
def test_every_fault_latches_until_reset(closed_loop, inject, expected) -> None:
    loop = closed_loop()
    loop.enable()
    inject(loop.sim)
    assert loop.run(0.5, lambda: loop.core.machine.state == DriverState.FAULT), _state(loop)
    kind, source = expected
    faults = loop.core.machine.faults
    assert any(f.kind == kind and source in (None, f.source) for f in faults), faults
    entry = loop.core.diagnostics(loop.t)[0]
    assert entry.level == 2 and kind.name in entry.message
    since = loop.t
    loop.run(0.1)
    assert not _frames(loop, "PC_Setpoint", since=since)
    controls = [_decoded(loop, f)["command"] for _, f in _frames(loop, "PC_Control", since=since)]
    assert controls and all(c == DeviceCommand.HOLD for c in controls)
    loop.sim.faults.__init__()  # the cause goes away; the fault stays latched
    loop.run(0.3)
    assert loop.core.machine.state == DriverState.FAULT
    _reset_and_reenable(loop)


def test_boot_timeout_without_a_controller(closed_loop) -> None:
    loop = closed_loop(boot_timeout=0.3)
    loop.sim.faults.bus_off = True
    loop.run(0.5)
    assert loop.core.machine.state == DriverState.FAULT
    assert [(f.kind, f.source) for f in loop.core.machine.faults] == [
        (FaultKind.BOOT_TIMEOUT, name) for name in ("legs_left", "legs_right", "arm")
    ]


def test_dropped_frames_are_counted_not_fatal(closed_loop) -> None:
    loop = closed_loop()
    loop.enable()
    loop.sim.faults.drop_probability = 0.2
    loop.run(0.5)
    assert _state(loop) == "ENABLED/ACTIVE", loop.core.machine.faults
    assert sum(s["lost_frames"] for s in loop.core.channel_stats) > 0


def test_malformed_and_unknown_frames_are_counted_and_ignored(closed_loop, codec) -> None:
    loop = closed_loop()
    loop.enable()
    core = loop.core
    core.handle_frame(0, 0x555, b"\x01\x02", loop.t)
    core.handle_frame(0, 0x300, b"\x01\x02", loop.t)  # wrong length
    core.handle_frame(
        0,
        0x300 + 29,
        codec.encode(
            "MC_Feedback_manip_3_q",
            {"position": 0.1, "velocity": 0.0, "pressure_a": 1e6, "pressure_b": 1e6, "axis_state": 3},
            1,
        ),
        loop.t,
    )  # arm cylinder on legs channel
    core.handle_frame(
        0,
        0x200,
        codec.encode("PC_Setpoint_leg1_coxa_cyl", {"position": 0.1, "velocity": 0.0, "force": 0.0, "mode": 1}, 1),
        loop.t,
    )  # another PC on the bus
    stats = core.channel_stats[0]
    assert (stats["unknown_ids"], stats["malformed"], stats["unexpected"]) == (1, 2, 1)
    loop.run(0.2)
    assert _state(loop) == "ENABLED/ACTIVE"


@pytest.mark.parametrize(
    "mutate",
    [
        lambda n, q: (n[:-1], q[:-1]),
        lambda n, q: (n, q[:-1]),
        lambda n, q: ([*n[:-1], "bogus"], q),
        lambda n, q: ([*n[:-1], n[0]], q),
        lambda n, q: (n, np.where(np.arange(24) == 3, np.nan, q)),
        lambda n, q: (n, np.where(np.arange(24) == 5, np.inf, q)),
    ],
    ids=["short", "short_position", "unknown_name", "duplicate", "nan", "inf"],
)
def test_bad_commands_are_rejected_and_change_nothing(closed_loop, robot, mutate) -> None:
    loop = closed_loop()
    loop.enable()
    names, q = mutate(list(robot.joint_names), loop.core.joint_feedback().position)
    before = loop.core.scheduler.latest
    with pytest.raises(CommandRejectedError):
        loop.core.handle_command(names, q, [], [], loop.t)
    assert loop.core.scheduler.latest is before and loop.core.stats["rejected_commands"] == 1
    assert loop.core.diagnostics(loop.t)[0].values["last_rejection"]


def test_disable_stops_through_hold(closed_loop) -> None:
    loop = closed_loop()
    loop.enable()
    loop.deliver(loop.core.request_disable(loop.t)[1])
    assert _state(loop) == "STOPPING"
    assert loop.run(0.5, lambda: _state(loop) == "DISABLED")
    assert loop.run(0.2, lambda: all(s == AxisState.DISABLED for s in loop.sim.axis_states()))


def test_clamps_are_reported_in_diagnostics(closed_loop, robot) -> None:
    loop = closed_loop()
    loop.run(0.1)
    q = loop.core.joint_feedback().position
    qd = np.zeros(24)
    qd[robot.joint_names.index("arm_2")] = 9.0
    loop.core.handle_command(list(robot.joint_names), q, qd, [], loop.t)
    limits = loop.core.diagnostics(loop.t)[1]
    assert limits.level == 1 and "arm_2_cyl velocity 9" not in limits.message
    assert "arm_2_cyl velocity" in limits.message and "max_velocity" in limits.message
