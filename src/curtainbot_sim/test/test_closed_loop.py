"""The stack without ROS: the machine behind the real driver core (CAN frames both ways) and
the real WBC core, in one loop at the graph's rates. Picks the 100 kg panel and holds it; a
dead WBC mid-stride leaves the tripod still (HOLD with the latched force feed-forward)."""

from __future__ import annotations

import numpy as np
import pytest

from curtainbot_hydraulics.driver_core import HydraulicsDriverCore
from curtainbot_hydraulics.protocol import AxisState, SuctionCommand
from curtainbot_wbc.config import default_wbc_config_path, load_wbc_config
from curtainbot_wbc.controller import WbcTargets, WholeBodyController
from curtainbot_wbc.dynamics import RobotState
from curtainbot_wbc.tasks import FootTarget, FrameTarget

PERIOD = 0.002  # [s] the WBC's and the simulation's publish period
DRIVER_EVERY = 5  # 200 Hz set-points / feedback handling: the driver's control timer


def command_frames(driver, robot, command, now: float) -> list[tuple[int, int, bytes]]:
    """The driver core's set-point frames for one WBC command, as (channel, frame ID, data)."""
    frames = driver.handle_command(
        robot.joint_names, command.joint_positions, command.joint_velocities, command.joint_torques, now
    )
    return [(f.channel, f.frame_id, f.data) for f in frames]


def suction_frame(codec, machine, command: SuctionCommand) -> tuple[int, int, bytes]:
    """PC_Gripper on the gripper's channel (the driver's part, by hand here)."""
    channel = machine.controller.gripper_channel
    return channel, codec.frame_id("PC_Gripper"), codec.encode("PC_Gripper", {"suction": int(command)}, 0)


def _state(machine, feedback) -> RobotState:
    base = machine.base_pose()
    linear, angular = machine.base_twist()
    w, x, y, z = base.quaternion
    return RobotState(base.position, np.array([x, y, z, w]), linear, angular, feedback.position, feedback.velocity)


@pytest.mark.timeout(120)
def test_takes_the_panel_over_and_holds_it_within_a_millimetre(robot, make_machine, codec, driver_config) -> None:
    machine = make_machine()
    driver = HydraulicsDriverCore(driver_config, robot, codec, 0.0)
    wbc = WholeBodyController(robot, load_wbc_config(default_wbc_config_path()), machine.joint_positions)
    to_machine: list = []
    targets = None
    enabled = False
    ee_errors = []
    for k in range(int(3.0 / PERIOD)):
        machine.receive_frames(to_machine)
        to_machine.clear()
        driver.handle_frames(machine.advance(PERIOD), machine.time)
        if k % DRIVER_EVERY == 0:
            to_machine += [(f.channel, f.frame_id, f.data) for f in driver.tick(machine.time)]
        if not enabled and machine.time > 0.1:
            to_machine += [(f.channel, f.frame_id, f.data) for f in driver.request_enable(machine.time)[1]]
            enabled = True
        feedback = driver.joint_feedback()
        if feedback is None:
            continue
        state = _state(machine, feedback)
        if targets is None:  # hold where the machine stands: the planner's stand
            dyn = wbc.dynamics
            dyn.update(*dyn.configuration(state))
            feet = [
                FootTarget(True, dyn.frame_placement(f).translation.copy(), np.zeros(3), np.zeros(3))
                for f in dyn.foot_frames
            ]
            targets = WbcTargets(
                FrameTarget.at_rest(dyn.frame_placement(dyn.base_frame)),
                FrameTarget.at_rest(dyn.frame_placement(dyn.ee_frame)),
                feet,
                0.0,
            )
            ee_target = machine.ee_pose().position.copy()
        if machine.time > 0.5 and not machine.suction:
            to_machine.append(suction_frame(codec, machine, SuctionCommand.ON))
            targets.payload_mass = 100.0  # the WBC carries it from here, as the planner's pick phase says
        command = wbc.step(state, targets)
        assert not command.fallback_active, command.fallback_reason
        to_machine += command_frames(driver, robot, command, machine.time)
        if machine.time > 0.5:
            ee_errors.append(np.linalg.norm(machine.ee_pose().position - ee_target))
    assert driver.machine.label == "ENABLED/ACTIVE"
    # Taking the 100 kg over from the rack dips the cup by a few mm (the hydraulic stiffness);
    # the loop brings it back under a millimetre within two seconds.
    assert machine.holders() == ("suction",) and max(ee_errors) < 0.01
    assert max(ee_errors[-int(0.5 / PERIOD) :]) < 1e-3
    assert machine.base_pose().position[2] > 0.8


@pytest.mark.timeout(240)
def test_the_watchdog_hold_keeps_a_tripod_with_the_panel_still(robot, make_machine, codec, driver_config) -> None:
    """The WBC stops mid-stride (trunk walking at 0.1 m/s, three legs in the air, 100 kg on the
    cup): the driver's watchdog and the controllers' set-point timeout HOLD every axis with the
    force feed-forward latched. Position loops alone let this robot slide 199 mm in 10 s (base
    and stance feet, measured); with the latched forces 2.5 mm base, 0.1 mm feet."""
    machine = make_machine()
    driver = HydraulicsDriverCore(driver_config, robot, codec, 0.0)
    wbc = WholeBodyController(robot, load_wbc_config(default_wbc_config_path()), machine.joint_positions)
    swing, speed, stop_at = (1, 3, 5), 0.1, 2.6  # leg2, leg4, leg6 up; stance on leg1, leg3, leg5
    to_machine: list = []
    targets = None
    enabled = False
    while machine.time < stop_at + 10.0:
        machine.receive_frames(to_machine)
        to_machine.clear()
        driver.handle_frames(machine.advance(PERIOD), machine.time)
        if round(machine.time / PERIOD) % DRIVER_EVERY == 0:
            to_machine += [(f.channel, f.frame_id, f.data) for f in driver.tick(machine.time)]
        if not enabled and machine.time > 0.1:
            to_machine += [(f.channel, f.frame_id, f.data) for f in driver.request_enable(machine.time)[1]]
            enabled = True
        feedback = driver.joint_feedback()
        if feedback is None or machine.time >= stop_at:
            continue  # from stop_at on, the WBC is dead: nothing goes to the driver
        state = _state(machine, feedback)
        if targets is None:
            dyn = wbc.dynamics
            dyn.update(*dyn.configuration(state))
            ground = [dyn.frame_placement(f).translation.copy() for f in dyn.foot_frames]
            base_start = dyn.frame_placement(dyn.base_frame).translation.copy()
            targets = WbcTargets(
                FrameTarget.at_rest(dyn.frame_placement(dyn.base_frame)),
                FrameTarget.at_rest(dyn.frame_placement(dyn.ee_frame)),
                [FootTarget(True, p.copy(), np.zeros(3), np.zeros(3)) for p in ground],
                0.0,
            )
        if machine.time > 0.5 and not machine.suction:
            to_machine.append(suction_frame(codec, machine, SuctionCommand.ON))
            targets.payload_mass = 100.0
        if machine.time >= 1.5:  # the stride: swing feet up 0.1 m and forward, the trunk forward
            s = min((machine.time - 1.5) / 1.5, 1.0)
            for i in swing:
                position = ground[i] + np.array([2 * speed * 1.5 * s, 0.0, 0.1 * s])
                targets.feet[i] = FootTarget(False, position, np.array([2 * speed, 0.0, 0.1 / 1.5]), np.zeros(3))
            targets.trunk.position = base_start + np.array([speed * (machine.time - 1.5), 0.0, 0.0])
            targets.trunk.linear_velocity = np.array([speed, 0.0, 0.0])
        command = wbc.step(state, targets)
        assert not command.fallback_active, command.fallback_reason
        to_machine += command_frames(driver, robot, command, machine.time)
        base_at_stop, feet_at_stop = machine.base_pose().position.copy(), machine.foot_positions().copy()
    assert driver.machine.label == "ENABLED/HOLD"
    assert all(s == AxisState.HOLD for s in machine.controller.axis_states())
    assert machine.holders() == ("suction",)
    assert np.linalg.norm(machine.base_pose().position - base_at_stop) < 0.01
    slide = np.linalg.norm((machine.foot_positions() - feet_at_stop)[:, :2], axis=1)
    assert slide[[0, 2, 4]].max() < 0.005, slide
