"""The planner's centre of mass (panel included) against first principles; the support
margin itself is curtainbot_model.support_polygon's, tested there."""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def test_center_of_mass_includes_the_panel_as_a_point_mass_on_ee_link(planner) -> None:
    model = planner.model
    arm_q = model.carry_joint_positions
    trunk_p, trunk_r = np.array([0.3, -0.2, 0.84]), pin.rpy.rpyToMatrix(0.02, -0.03, 0.4)
    feet = np.array(planner.standing_start(0.0, 0.3, -0.2, 0.4).feet)
    leg_q = model.leg_joint_positions(trunk_p, trunk_r, feet)
    bare = model.center_of_mass(trunk_p, trunk_r, leg_q, arm_q, 0.0)
    loaded = model.center_of_mass(trunk_p, trunk_r, leg_q, arm_q, 100.0)
    ee_p, ee_r = model.ee_pose_in_world(trunk_p, trunk_r, arm_q)
    panel = ee_p + ee_r @ np.asarray(planner.robot.payload_com_in_ee)
    mass = planner.robot.total_mass()
    np.testing.assert_allclose(loaded, (mass * bare + 100.0 * panel) / (mass + 100.0), atol=1e-9)
    # the bare COM by summing the links' masses at their placements (first principles)
    q = model.configuration(trunk_p, trunk_r, leg_q, arm_q)
    data = model.model.createData()
    pin.forwardKinematics(model.model, data, q)
    total = sum(
        model.model.inertias[j].mass * data.oMi[j].act(model.model.inertias[j].lever)
        for j in range(1, model.model.njoints)
    )
    np.testing.assert_allclose(bare, total / mass, atol=1e-9)
