"""Support margin against hand-computed polygons, and the Pinocchio COM against first principles."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from curtainbot_planner.stability import convex_hull, support_margin


def cross2(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def test_square_margin_is_the_distance_to_the_nearest_edge() -> None:
    square = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0], [0.2, 0.1]])  # an interior point too
    assert len(convex_hull(square)) == 4
    assert support_margin(square, [0.0, 0.0]) == pytest.approx(1.0)
    assert support_margin(square, [0.7, 0.0]) == pytest.approx(0.3)
    assert support_margin(square, [1.5, 0.0]) == pytest.approx(-0.5)


def test_equilateral_tripod_margin_is_its_inradius() -> None:
    radius = 1.58
    feet = [[radius * math.cos(a), radius * math.sin(a)] for a in np.radians([-30.0, 90.0, 210.0])]
    assert support_margin(np.array(feet), [0.0, 0.0]) == pytest.approx(radius / 2.0)


def test_fewer_than_three_feet_give_no_support() -> None:
    assert support_margin(np.array([[0.0, 0.0], [1.0, 0.0]]), [0.5, 0.0]) == -math.inf


@settings(max_examples=30, deadline=None)
@given(
    st.lists(st.tuples(st.floats(-2, 2), st.floats(-2, 2)), min_size=3, max_size=6), st.floats(-2, 2), st.floats(-2, 2)
)
def test_margin_sign_matches_containment(points, x, y) -> None:
    points = np.array(points)
    hull = convex_hull(points)
    if len(hull) < 3 or abs(cross2(hull[1] - hull[0], hull[2] - hull[0])) < 1e-3:
        return
    inside = all(cross2(b - a, np.array([x, y]) - a) >= 0 for a, b in zip(hull, np.roll(hull, -1, axis=0)))
    margin = support_margin(points, [x, y])
    assert (margin >= -1e-12) == inside or abs(margin) < 1e-9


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
