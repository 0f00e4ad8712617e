"""Arm IK recovers the arm's own forward kinematics; leg joints put the feet where asked."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from hypothesis import given, settings
from hypothesis import strategies as st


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


def test_arm_ik_reports_a_pose_off_the_slew_plane_as_not_converged(planner) -> None:
    """ee_link's x axis always lies in arm_1's slew plane (no wrist yaw): a panel yawed
    against the direction to it cannot be held exactly."""
    model = planner.model
    trunk_p, trunk_r = np.array([0.0, 0.0, 0.84]), np.eye(3)
    target_p = np.array([2.3, 0.6, 1.6])  # to the left of straight ahead...
    result = model.solve_arm_ik(trunk_p, trunk_r, target_p, np.eye(3))  # ...but facing straight ahead
    assert not result.converged
    assert result.orientation_error > planner.config.arm.ik_orientation_tolerance


def test_leg_joint_positions_put_the_feet_on_their_footholds(planner) -> None:
    start = planner.standing_start(0.0, 1.0, 2.0, 0.7)
    trunk = start.trunk
    feet = np.array(start.feet)
    leg_q = planner.model.leg_joint_positions(trunk.position, trunk.rotation, feet)
    for leg, q in zip(planner.model.legs, leg_q):
        foot = trunk.position + trunk.rotation @ leg.foot_position_in_base(q)
        assert np.min(np.linalg.norm(feet - foot, axis=1)) < 1e-9
    np.testing.assert_allclose(feet[:, 2], planner.robot.legs[0].foot_radius)
