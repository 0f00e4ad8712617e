"""The simulated vacuum gripper: its first-order vacuum against the analytic exponential, the
fail-safe valve in every state, the release refused outside ACTIVE, MC_Gripper and the alarm."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from curtainbot_hydraulics.bus_layout import build_layout
from curtainbot_hydraulics.protocol import (
    CONTROLLER_AXIS,
    AxisState,
    DeviceCommand,
    FaultCode,
    SetpointMode,
    SuctionCommand,
)
from curtainbot_hydraulics.simulated_controller import SimulatedMotionController
from curtainbot_hydraulics.simulated_gripper import GripperParameters, SimulatedGripper

P = GripperParameters()


# The gripper alone -------------------------------------------------------------------------
@given(h=st.floats(0.0005, 0.02), seconds=st.floats(0.05, 2.0))
def test_pump_down_and_vent_follow_the_analytic_exponential(h: float, seconds: float) -> None:
    gripper = SimulatedGripper(suction_on=True)
    gripper.panel_present = True
    steps = max(1, round(seconds / h))
    for _ in range(steps):
        gripper.step(h)
    t = steps * h
    assert gripper.vacuum == pytest.approx(P.supply_vacuum * (1.0 - math.exp(-t / P.pump_down_tau)), rel=1e-9)
    start = gripper.vacuum
    assert gripper.command(False, release_allowed=True)
    for _ in range(steps):
        gripper.step(h)
    assert gripper.vacuum == pytest.approx(start * math.exp(-t / P.vent_tau), rel=1e-9, abs=1e-9)


def test_a_leak_settles_at_the_conductances_balance_below_the_threshold() -> None:
    gripper = SimulatedGripper(suction_on=True)
    gripper.panel_present, gripper.vacuum, gripper.leak = True, P.supply_vacuum, True
    pump, leak = 1.0 / P.pump_down_tau, 1.0 / P.leak_tau
    equilibrium, tau = P.supply_vacuum * pump / (pump + leak), 1.0 / (pump + leak)
    crossing = tau * math.log((P.supply_vacuum - equilibrium) / (P.hold_threshold - equilibrium))
    t = 0.0
    while gripper.vacuum >= P.hold_threshold:
        gripper.step(0.001)
        t += 0.001
    assert t == pytest.approx(crossing, abs=0.0011) and crossing < 0.3
    for _ in range(2000):
        gripper.step(0.001)
    assert gripper.vacuum == pytest.approx(equilibrium, rel=1e-6) and gripper.vacuum_alarm


def test_an_open_cup_reads_no_vacuum_and_a_normal_pump_down_raises_no_alarm() -> None:
    gripper = SimulatedGripper(suction_on=True)
    for _ in range(100):
        gripper.step(0.01)
    assert gripper.vacuum == 0.0 and not gripper.vacuum_alarm  # nothing on the cup
    gripper.panel_present = True
    alarms = []
    for _ in range(100):
        gripper.step(0.01)
        alarms.append(gripper.vacuum_alarm)
    assert not any(alarms) and gripper.vacuum > P.hold_threshold


def test_a_seal_that_never_reaches_the_threshold_alarms_after_the_seal_timeout() -> None:
    gripper = SimulatedGripper(suction_on=True)
    gripper.panel_present, gripper.leak = True, True
    gripper.p = GripperParameters(leak_tau=0.05)  # equilibrium 11 kPa
    t = 0.0
    while not gripper.vacuum_alarm:
        gripper.step(0.01)
        t += 0.01
    assert t == pytest.approx(P.seal_timeout, abs=0.011)


def test_power_loss_keeps_the_suction_and_the_vacuum() -> None:
    gripper = SimulatedGripper(suction_on=True)
    gripper.panel_present, gripper.vacuum = True, 75e3
    gripper.power_loss()
    assert not gripper.command(False, release_allowed=True)  # an unpowered valve cannot vent
    for _ in range(1000):
        gripper.step(0.01)
    assert gripper.suction_on and gripper.vacuum == 75e3  # check valve and reservoir
    gripper.power_restore()
    assert gripper.suction_on
    assert not gripper.command(False, release_allowed=True)  # a release needs a fresh ON first
    assert gripper.command(True, release_allowed=True) and gripper.command(False, release_allowed=True)


def test_a_refused_release_is_not_carried_out_later() -> None:
    gripper = SimulatedGripper(suction_on=True)
    assert not gripper.command(False, release_allowed=False)
    assert not gripper.command(False, release_allowed=True)  # still the same (refused) OFF stream
    assert gripper.suction_on and gripper.releases_refused == 1
    assert gripper.command(True, release_allowed=False)
    assert gripper.command(False, release_allowed=True) and not gripper.suction_on


# The gripper in the motion controller, driven by encoded frames ----------------------------
class Pc:
    """The PC's side, by hand: PC_Control every 20 ms, set-points every 5 ms, PC_Gripper on demand."""

    def __init__(self, robot, codec, layout: str = "legs_left_right_arm") -> None:
        self.codec = codec
        self.sim = SimulatedMotionController(robot, codec, build_layout(layout, robot.cylinder_names))
        self.n_channels = len(self.sim.layout.channels)
        self.command = DeviceCommand.DISABLE
        self.heartbeat = True
        self.received: list = []
        self.counter = 0
        self.t = 0.0

    def _frame(self, channel: int, name: str, values: dict) -> tuple[int, int, bytes]:
        self.counter += 1
        return channel, self.codec.frame_id(name), self.codec.encode(name, values, self.counter % 16)

    def suction(self, command: SuctionCommand, channel: int | None = None) -> None:
        channel = self.sim.gripper_channel if channel is None else channel
        self.sim.receive_frames([self._frame(channel, "PC_Gripper", {"suction": int(command)})])

    def estop(self) -> None:
        self.sim.receive_frames([self._frame(0, "PC_EStop", {"estop": 1})])

    def run(self, seconds: float, force: float = 0.0) -> None:
        sim = self.sim
        for _ in range(round(seconds / 0.005)):
            frames = []
            if self.heartbeat and round(self.t / 0.005) % 4 == 0:
                frames += [
                    self._frame(k, "PC_Control", {"command": int(self.command), "fault_reset": 0, "pc_state": 0})
                    for k in range(self.n_channels)
                ]
            if self.heartbeat and self.command == DeviceCommand.ACTIVE:
                frames += [
                    self._frame(
                        int(sim.channel_of[i]),
                        f"PC_Setpoint_{name}",
                        {
                            "position": float(sim.hold_extension[i]),
                            "velocity": 0.0,
                            "force": force,
                            "mode": int(SetpointMode.POSITION_FORCE_FF),
                        },
                    )
                    for i, name in enumerate(sim.names)
                ]
            sim.receive_frames(frames)
            self.received += sim.advance(0.005)
            self.t += 0.005

    def decoded(self, name: str) -> list[dict]:
        frame_id = self.codec.frame_id(name)
        return [dict(self.codec.decode(f, d).signals) | {"_channel": c} for c, f, d in self.received if f == frame_id]

    def activate(self) -> None:
        self.command = DeviceCommand.HOLD
        self.run(0.1)
        self.command = DeviceCommand.ACTIVE
        self.run(0.05)
        assert all(s == AxisState.ACTIVE for s in self.sim.axis_states())


@pytest.fixture
def pc(robot, codec) -> Pc:
    return Pc(robot, codec)


def test_the_gripper_lives_on_the_manipulators_channel(robot, codec) -> None:
    for layout, channel in (("legs_left_right_arm", 2), ("legs_arm", 1), ("single", 0)):
        sim = Pc(robot, codec, layout).sim
        assert sim.gripper_channel == channel
        assert sim.layout.channels[channel].cylinder_indices[-1] == robot.cylinder_names.index("manip_3_q")


def test_mc_gripper_every_10_ms_on_its_channel_and_pc_gripper_elsewhere_is_refused(pc) -> None:
    pc.run(0.5)
    feedback = pc.decoded("MC_Gripper")
    assert {f["_channel"] for f in feedback} == {2}
    assert len(feedback) == pytest.approx(50, abs=1)
    assert not any(f["suction_on"] or f["panel_present"] or f["vacuum_alarm"] for f in feedback)
    pc.suction(SuctionCommand.ON, channel=0)
    assert not pc.sim.gripper.suction_on and pc.sim.stats["rx_errors"] == 1
    pc.suction(SuctionCommand.ON)
    pc.sim.gripper.panel_present = True
    pc.run(0.5)
    last = pc.decoded("MC_Gripper")[-1]
    expected = P.supply_vacuum * (1.0 - math.exp(-0.5 / P.pump_down_tau))
    assert last["suction_on"] and last["panel_present"] and not last["vacuum_alarm"]
    assert last["vacuum"] == pytest.approx(expected, abs=100.0)  # 100 Pa resolution


@pytest.mark.parametrize("state", ["DISABLED", "HOLD", "estop", "fault", "pc_heartbeat_lost", "power_loss"])
def test_the_fail_safe_keeps_the_suction_on(pc, state: str) -> None:
    pc.suction(SuctionCommand.ON)
    pc.sim.gripper.panel_present = True
    pc.activate()
    pc.run(1.0)  # pumped down
    if state == "DISABLED":
        pc.command = DeviceCommand.DISABLE
    elif state == "HOLD":
        pc.command = DeviceCommand.HOLD
    elif state == "estop":
        pc.estop()
    elif state == "fault":
        pc.sim.inject_axis_fault(pc.sim.layout.channels[2].cylinder_indices[0])
    elif state == "pc_heartbeat_lost":
        pc.heartbeat = False
    elif state == "power_loss":
        pc.sim.gripper.power_loss()
    pc.run(0.3)
    pc.suction(SuctionCommand.OFF)
    pc.run(1.0)
    pc.suction(SuctionCommand.OFF)
    assert pc.sim.gripper.suction_on, state
    assert pc.sim.gripper.vacuum > P.hold_threshold, state
    assert all(f["suction_on"] for f in pc.decoded("MC_Gripper")[-10:]) or state == "power_loss"


def test_release_is_obeyed_in_active_and_vents_the_cup(pc) -> None:
    pc.suction(SuctionCommand.ON)
    pc.sim.gripper.panel_present = True
    pc.activate()
    pc.run(1.0)
    pc.suction(SuctionCommand.OFF)
    assert not pc.sim.gripper.suction_on
    start = pc.sim.gripper.vacuum
    pc.run(0.3)
    assert pc.sim.gripper.vacuum == pytest.approx(start * math.exp(-0.3 / P.vent_tau), rel=1e-6)
    assert not any(f["fault_code"] == FaultCode.VACUUM_LOW for f in pc.decoded("MC_Emcy"))  # released, no alarm


def test_a_leak_raises_the_alarm_and_one_vacuum_low_emcy(pc) -> None:
    pc.suction(SuctionCommand.ON)
    pc.sim.gripper.panel_present = True
    pc.activate()
    pc.run(1.0)
    assert not pc.decoded("MC_Emcy")
    pc.sim.inject_vacuum_leak()
    pc.run(1.0)
    emcy = pc.decoded("MC_Emcy")
    assert [(e["axis"], e["fault_code"], e["_channel"]) for e in emcy] == [(CONTROLLER_AXIS, FaultCode.VACUUM_LOW, 2)]
    alarms = [f["vacuum_alarm"] for f in pc.decoded("MC_Gripper")]
    assert alarms[-1] and pc.sim.stats["vacuum_alarms"] == 1
    pc.sim.inject_vacuum_leak(False)
    pc.run(1.0)
    assert not pc.decoded("MC_Gripper")[-1]["vacuum_alarm"]


# HOLD keeps the loads ----------------------------------------------------------------------
def test_hold_latches_the_force_feed_forward_of_the_last_active_setpoint(pc) -> None:
    pc.activate()
    pc.run(0.1, force=5000.0)
    np.testing.assert_array_equal(pc.sim.force_ff, 5000.0)
    pc.command = DeviceCommand.HOLD
    pc.run(0.1, force=5000.0)
    sim = pc.sim
    assert all(s == AxisState.HOLD for s in sim.axis_states())
    np.testing.assert_array_equal(sim.hold_force, 5000.0)
    pc.command = DeviceCommand.ACTIVE  # back to ACTIVE: the latched force until the next set-point
    pc.heartbeat = False
    pc.run(0.005)
    np.testing.assert_array_equal(sim.force_ff, 5000.0)
    pc.heartbeat = True
    pc.command = DeviceCommand.DISABLE
    pc.run(0.05)
    pc.command = DeviceCommand.HOLD
    pc.run(0.05)
    assert np.all(np.isnan(sim.hold_force))  # from DISABLED: no stale load
