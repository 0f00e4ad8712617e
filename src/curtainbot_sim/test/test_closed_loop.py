"""The stack without ROS: the machine behind the real driver core (CAN frames both ways) and
the real WBC core, in one loop at the graph's rates. Picks the 100 kg panel and holds it."""

from __future__ import annotations

import numpy as np
import pytest

from curtainbot_hydraulics.driver_core import HydraulicsDriverCore
from curtainbot_hydraulics.protocol import SuctionCommand
from curtainbot_wbc.config import default_wbc_config_path, load_wbc_config
from curtainbot_wbc.controller import WbcTargets, WholeBodyController
from curtainbot_wbc.dynamics import RobotState
from curtainbot_wbc.tasks import FootTarget, FrameTarget

PERIOD = 0.002  # [s] the WBC's and the simulation's publish period
DRIVER_EVERY = 5  # 200 Hz set-points / feedback handling: the driver's control timer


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
        to_machine += [
            (f.channel, f.frame_id, f.data)
            for f in driver.handle_command(
                robot.joint_names,
                command.joint_positions,
                command.joint_velocities,
                command.joint_torques,
                machine.time,
            )
        ]
        if machine.time > 0.5:
            ee_errors.append(np.linalg.norm(machine.ee_pose().position - ee_target))
    assert driver.machine.label == "ENABLED/ACTIVE"
    # Taking the 100 kg over from the rack dips the cup by a few mm (the hydraulic stiffness);
    # the loop brings it back under a millimetre within two seconds.
    assert machine.holders() == ("suction",) and max(ee_errors) < 0.01
    assert max(ee_errors[-int(0.5 / PERIOD) :]) < 1e-3
    assert machine.base_pose().position[2] > 0.8
