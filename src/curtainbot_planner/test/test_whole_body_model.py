"""Arm IK recovers the arm's own forward kinematics; leg joints put the feet where asked."""

from __future__ import annotations

import sys
import threading
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from curtainbot_model.config import parse_robot_config
from curtainbot_planner.exceptions import PlannerConfigError
from curtainbot_planner.whole_body_model import WholeBodyModel


@settings(max_examples=15, deadline=None)
@given(st.lists(st.floats(0.1, 0.9), min_size=6, max_size=6), st.floats(-0.2, 0.2), st.floats(0.7, 0.95))
def test_arm_ik_reaches_poses_the_arm_can_take(planner, fractions, yaw, height) -> None:
    model = planner.model
    q_true = model.arm_lower + np.array(fractions) * (model.arm_upper - model.arm_lower)
    trunk_p, trunk_r = np.array([0.5, 0.2, height]), pin.rpy.rpyToMatrix(0.0, 0.03, yaw)
    target_p, target_r = model.ee_pose_in_world(trunk_p, trunk_r, q_true)
    result = model.solve_arm_ik(trunk_p, trunk_r, target_p, target_r, model.carry_joint_positions)
    assert result.converged, result
    got_p, got_r = model.ee_pose_in_world(trunk_p, trunk_r, result.joint_positions)
    assert np.linalg.norm(got_p - target_p) <= planner.config.arm.ik_position_tolerance
    assert np.linalg.norm(pin.log3(got_r.T @ target_r)) <= planner.config.arm.ik_orientation_tolerance
    assert np.all(result.joint_positions >= model.arm_lower) and np.all(result.joint_positions <= model.arm_upper)


@pytest.mark.timeout(60)
def test_the_arm_ik_is_exact_while_another_thread_measures_the_arm(planner) -> None:
    """The planner node solves a goal's IK in a planning thread while its timer measures
    ee_link by forward kinematics on the same model: the solutions must be those of the IK
    alone (a shared Pinocchio Data rejected a reachable goal as outside the workspace)."""
    model = planner.model
    trunk_p, trunk_r = np.array([0.0, 0.0, 0.84]), np.eye(3)
    targets = [(np.array([2.3, y, 1.6]), np.eye(3)) for y in np.linspace(-0.4, 0.4, 5)]
    alone = [model.solve_arm_ik(trunk_p, trunk_r, p, r).joint_positions for p, r in targets]
    stop = threading.Event()

    def measure() -> None:
        q = model.arm_lower + 0.3 * (model.arm_upper - model.arm_lower)  # far from the IK's iterates
        while not stop.is_set():
            model.ee_pose_in_world(trunk_p, trunk_r, q)
            model.arm_gravity_torques(trunk_r, q, 100.0)

    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)  # switch threads as often as the interpreter can
    measurer = threading.Thread(target=measure, daemon=True)
    measurer.start()
    try:
        for _ in range(4):
            shared = [model.solve_arm_ik(trunk_p, trunk_r, p, r).joint_positions for p, r in targets]
            np.testing.assert_array_equal(np.array(shared), np.array(alone))
    finally:
        stop.set()
        measurer.join(timeout=10.0)
        sys.setswitchinterval(interval)


def test_arm_ik_holds_a_panel_square_to_a_facade_off_the_slew_plane(planner) -> None:
    """The wrist yaw (manip_2) lets ee_link's x leave arm_1's slew plane: a panel to the
    left of straight ahead but facing straight ahead is held exactly, the yaw turning
    against the slew (arm_2 + arm_3 + manip_1 = 0 keeps the panel vertical)."""
    model = planner.model
    trunk_p, trunk_r = np.array([0.0, 0.0, 0.84]), np.eye(3)
    target_p = np.array([2.3, 0.6, 1.6])  # to the left of straight ahead...
    result = model.solve_arm_ik(trunk_p, trunk_r, target_p, np.eye(3))  # ...but facing straight ahead
    assert result.converged, result
    got_p, got_r = model.ee_pose_in_world(trunk_p, trunk_r, result.joint_positions)
    assert np.linalg.norm(got_p - target_p) <= planner.config.arm.ik_position_tolerance
    assert np.linalg.norm(pin.log3(got_r.T)) <= planner.config.arm.ik_orientation_tolerance
    robot = planner.robot
    ee_origin = next(xyz for frame, _, xyz in robot.fixed_frames if frame == "ee_link")
    behind = robot.joint("manip_3").origin_xyz[0] + ee_origin[0]  # manip_2's axis, behind ee_link along its x
    wrist = target_p - behind * np.array([1.0, 0.0, 0.0]) - trunk_p
    slew, yaw = result.joint_positions[0], result.joint_positions[4]
    assert slew == pytest.approx(np.arctan2(wrist[1], wrist[0] - robot.arm_mount_xyz[0]), abs=1e-3)
    assert yaw == pytest.approx(-slew, abs=1e-3)


def test_arm_ik_reports_a_panel_turned_past_the_wrist_yaw_as_not_converged(planner) -> None:
    """Facing sideways (90 deg) straight ahead of the robot needs about 1.9 rad of yaw on
    top of the slew the position fixes, beyond manip_2's limits."""
    model = planner.model
    trunk_p, trunk_r = np.array([0.0, 0.0, 0.84]), np.eye(3)
    target_r = pin.rpy.rpyToMatrix(0.0, 0.0, np.pi / 2.0)
    result = model.solve_arm_ik(trunk_p, trunk_r, np.array([2.3, 0.0, 1.6]), target_r)
    assert not result.converged
    assert result.orientation_error > planner.config.arm.ik_orientation_tolerance


def test_an_arm_without_the_wrist_yaw_is_refused(planner) -> None:
    """The IK seeds rely on slew, three pitch joints, yaw, roll: the former two-pitch
    manipulator (manip_2 about -y) is refused with the axes, not planned badly."""
    raw = yaml.safe_load(Path(planner.robot.source).read_text())
    raw["arm"]["chain"][4]["axis"] = [0, -1, 0]
    with pytest.raises(PlannerConfigError, match=r"arm\.chain axes"):
        WholeBodyModel(parse_robot_config(raw, Path("two_pitch.yaml")), planner.config.arm)


def test_leg_joint_positions_put_the_feet_on_their_footholds(planner) -> None:
    start = planner.standing_start(0.0, 1.0, 2.0, 0.7)
    trunk = start.trunk
    feet = np.array(start.feet)
    leg_q = planner.model.leg_joint_positions(trunk.position, trunk.rotation, feet)
    for leg, q in zip(planner.model.legs, leg_q):
        foot = trunk.position + trunk.rotation @ leg.foot_position_in_base(q)
        assert np.min(np.linalg.norm(feet - foot, axis=1)) < 1e-9
    np.testing.assert_allclose(feet[:, 2], planner.robot.legs[0].foot_radius)
