"""The WBC regression over a bag whose joint_commands the real WBC core produced (a standing
robot asked to raise its trunk, joints following the commands): it passes, it points at the
tampered cycles of a tampered bag, and it recognises an input the recorder saw late."""

from __future__ import annotations

import copy

import numpy as np
import pinocchio as pin
import pytest
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

from curtainbot_bags.bag_writer import BagWriter
from curtainbot_bags.wbc_regression import main, run_wbc_regression
from curtainbot_model.model_report import standing_base_height, standing_leg_configuration
from curtainbot_msgs.msg import EndEffectorTarget, FootTarget, SwingFootTargets, TrunkTarget
from curtainbot_wbc import conversions
from curtainbot_wbc.config import default_wbc_config_path, load_wbc_config
from curtainbot_wbc.controller import WholeBodyController
from curtainbot_wbc.dynamics import RobotState

ARM_POSTURE = {"arm_1": 0.0, "arm_2": 0.5, "arm_3": -1.0, "manip_1": 0.2, "manip_2": 0.0, "manip_3": 0.0}
CYCLES = 24
SIM_START = 50.0  # [s]
WALL_START = 1_700_000_000 * 10**9  # [ns]


def _stamp(msg, seconds: float) -> None:
    msg.header.stamp.sec = int(seconds)
    msg.header.stamp.nanosec = round((seconds - int(seconds)) * 1e9)
    msg.header.frame_id = "odom"


def _pose(msg, placement, lift: float = 0.0) -> None:
    msg.position.x, msg.position.y, msg.position.z = (float(v) for v in placement.translation)
    msg.position.z += lift
    q = pin.Quaternion(placement.rotation)
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = q.x, q.y, q.z, q.w


def _record(path, robot, race_at: int | None = None) -> list[tuple[int, str, str, object]]:
    """Run the core for CYCLES cycles as the node does and write the bag; returns its entries."""
    config = load_wbc_config(default_wbc_config_path())
    period = config.period
    joints = {**standing_leg_configuration(robot), **ARM_POSTURE}
    positions = np.array([joints[name] for name in robot.joint_names])
    velocities = np.zeros_like(positions)
    state = RobotState.at_rest(standing_base_height(robot), positions)
    controller = WholeBodyController(robot, config)
    dyn = controller.dynamics
    q, v = dyn.configuration(state)
    dyn.update(q, v)
    trunk, ee, feet = TrunkTarget(), EndEffectorTarget(), SwingFootTargets()
    _pose(trunk.pose, dyn.frame_placement(dyn.base_frame), lift=0.02)  # raise the trunk 2 cm
    _pose(ee.pose, dyn.frame_placement(dyn.ee_frame))
    stance = []
    for i, frame in enumerate(dyn.foot_frames):
        foot = FootTarget(leg_name=robot.legs[i].name, in_contact=True)
        foot.position.x, foot.position.y, foot.position.z = (float(c) for c in dyn.frame_placement(frame).translation)
        stance.append(foot)
    feet.feet = stance  # a fixed array of six
    base = Odometry(child_frame_id="base_link")
    base.pose.pose.position.z = float(state.base_position[2])
    base.pose.pose.orientation.w = 1.0
    index = conversions.JointStateIndex(robot.joint_names)
    entries = []
    for k in range(CYCLES):
        now = SIM_START + k * period
        wall = WALL_START + round(k * period * 1e9)
        if k % 5 == 0:  # the planner at 100 Hz
            for msg, topic, msgtype in (
                (trunk, "/trunk_target", "TrunkTarget"),
                (ee, "/end_effector_target", "EndEffectorTarget"),
                (feet, "/swing_foot_targets", "SwingFootTargets"),
            ):
                msg = copy.deepcopy(msg)
                _stamp(msg, now)
                entries.append((wall - 300_000, topic, f"curtainbot_msgs/msg/{msgtype}", msg))
        measured = JointState(name=list(robot.joint_names), position=positions.tolist(), velocity=velocities.tolist())
        _stamp(measured, now)
        joint_log_time = wall + 900_000 if k == race_at else wall - 200_000  # seen by the recorder late
        entries.append((joint_log_time, "/joint_states", "sensor_msgs/msg/JointState", measured))
        odometry = copy.deepcopy(base)
        _stamp(odometry, now)
        entries.append((wall - 100_000, "/base_state", "nav_msgs/msg/Odometry", odometry))
        latest = {e[1]: e[3] for e in sorted(entries, key=lambda e: e[0]) if e[1] != "/joint_commands"}
        latest["/joint_states"] = measured  # what the WBC had, whatever the recorder saw
        robot_state = conversions.robot_state(latest["/base_state"], measured, index)
        targets = conversions.targets(
            latest["/trunk_target"],
            latest["/end_effector_target"],
            latest["/swing_foot_targets"],
            tuple(leg.name for leg in robot.legs),
        )
        if k == 0:
            controller.posture_reference = robot_state.joint_positions.copy()  # as the node does
        command = controller.step(robot_state, targets)
        assert not command.fallback_active, command.fallback_reason
        message = conversions.joint_command(command, robot.joint_names, measured.header.stamp)
        entries.append((wall + 800_000, "/joint_commands", "curtainbot_msgs/msg/JointCommand", message))
        positions, velocities = command.joint_positions.copy(), command.joint_velocities.copy()  # joints follow
    _write(path, entries)
    return entries


def _write(path, entries) -> None:
    with BagWriter(path) as writer:
        for log_time, topic, msgtype, msg in sorted(entries, key=lambda e: e[0]):
            writer.write(topic, msgtype, log_time, serialize_message(msg))


def _tampered(path, entries, cycle: int, field: str, joint: int, delta: float) -> None:
    commands = [e for e in entries if e[1] == "/joint_commands"]
    changed = copy.deepcopy(commands[cycle][3])
    values = list(getattr(changed, field))
    values[joint] += delta
    setattr(changed, field, values)
    _write(path, [(*e[:3], changed) if e is commands[cycle] else e for e in entries])


@pytest.fixture(scope="module")
def recording(tmp_path_factory, robot):
    path = tmp_path_factory.mktemp("regression") / "bag"
    return path, _record(path, robot)


@pytest.mark.timeout(120)
def test_a_bag_of_the_real_core_passes_in_both_modes(recording, robot) -> None:
    path, entries = recording
    commands = [e[3] for e in entries if e[1] == "/joint_commands"]
    assert max(abs(a) for c in commands for a in c.acceleration) > 0.1  # the robot moves: a real check
    assert main([str(path)]) == 0
    for free_running in (False, True):
        result = run_wbc_regression(path, robot=robot, free_running=free_running, strict=True)
        assert result.passed and result.compared == CYCLES and result.matched == CYCLES
        for difference in result.fields.values():
            assert difference.max_abs <= difference.tolerance


@pytest.mark.timeout(120)
@pytest.mark.parametrize(
    ("field", "joint", "delta", "seeded_cycles", "free_cycles"),
    [("effort", 4, 0.5, [7], [7]), ("position", 10, 1e-4, [7, 8], [7])],
    ids=["effort", "position"],
)
def test_a_tampered_bag_fails_at_the_tampered_cycle(
    recording, robot, tmp_path, field, joint, delta, seeded_cycles, free_cycles
) -> None:
    _, entries = recording
    _tampered(tmp_path / "bag", entries, 7, field, joint, delta)
    seeded = run_wbc_regression(tmp_path / "bag", robot=robot)
    # A tampered desired position is also where the next cycle integrates from.
    assert not seeded.passed and seeded.mismatched_cycles == seeded_cycles
    assert seeded.fields[field].max_abs == pytest.approx(delta, rel=1e-6)
    assert seeded.fields[field].worst_cycle == 7 and seeded.fields[field].worst_joint == robot.joint_names[joint]
    free = run_wbc_regression(tmp_path / "bag", robot=robot, free_running=True)
    assert not free.passed and free.mismatched_cycles == free_cycles
    assert main([str(tmp_path / "bag")]) == 1


@pytest.mark.timeout(120)
def test_an_input_the_recorder_saw_late_is_recognised(robot, tmp_path) -> None:
    _record(tmp_path / "bag", robot, race_at=12)
    result = run_wbc_regression(tmp_path / "bag", robot=robot)
    assert result.passed and result.matched_shifted == 1 and result.matched == CYCLES - 1
    strict = run_wbc_regression(tmp_path / "bag", robot=robot, strict=True)
    assert not strict.passed and strict.mismatched_cycles == [12]
