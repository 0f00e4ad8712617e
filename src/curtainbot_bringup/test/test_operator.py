"""The operator's InstallPanel goal carries the scenario's mark (no ROS traffic)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from curtainbot_bringup.operator import install_goal
from curtainbot_sim.scenarios import Goal
from curtainbot_sim.scene import MountKind


def test_install_goal_has_the_mark_the_mass_the_walk_and_the_adjustment() -> None:
    rpy = (0.1, -0.4, 2.5)
    goal = Goal(
        "install_panel",
        MountKind.CEILING,
        np.array([1.2, -0.3, 3.4]),
        rpy,
        80.0,
        (0.0, 0.05, 0.01),
        angle_adjustment=(0.0, 0.0, 0.17),
    )
    message = install_goal(goal)
    assert message.task_type == int(MountKind.CEILING) and message.panel_target.header.frame_id == "odom"
    p, o = message.panel_target.pose.position, message.panel_target.pose.orientation
    assert (p.x, p.y, p.z) == pytest.approx((1.2, -0.3, 3.4))
    # Fixed-axis roll, pitch, yaw (REP 103), independently of the code under test.
    expected = Rotation.from_euler("xyz", rpy).as_matrix()
    assert Rotation.from_quat([o.x, o.y, o.z, o.w]).as_matrix() == pytest.approx(expected, abs=1e-12)
    assert message.panel_mass == 80.0 and message.walk_while_installing
    assert (message.walk_velocity.linear.y, message.walk_velocity.angular.z) == (0.05, 0.01)
    assert message.angle_adjustment.z == pytest.approx(0.17)
