"""Installation plans: each task reaches its target pose in odom within the docking
tolerance, also while the trunk walks, with the arm (IK) holding the plan; infeasible
targets are refused with the reason; the panel's angle changes while walking."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from curtainbot_planner.exceptions import InfeasibleGoalError, UnreachableGoalError
from curtainbot_planner.installation_task import TaskType
from curtainbot_planner.planner_config import PHASE_NAMES
from curtainbot_planner.rotations import angle_between, rotation_from_rpy

pytestmark = pytest.mark.timeout(90)

# Targets inside the arm's workspace (see the README: the arm's reach per panel orientation).
WALL = (TaskType.WALL, np.array([2.5, 0.0, 1.6]), rotation_from_rpy(0.0, 0.0, 0.0))
CEILING = (TaskType.CEILING, np.array([1.5, 0.0, 3.2]), rotation_from_rpy(0.0, -math.pi / 2.0, 0.0))
FLOOR = (TaskType.FLOOR, np.array([1.3, 0.0, 0.1]), rotation_from_rpy(0.0, math.pi / 2.0, 0.0))
CEILING_WALKING = (TaskType.CEILING, np.array([1.4, 0.0, 3.3]), CEILING[2])


def docking_errors(planner, motion, target_p, target_r):
    """ee_link pose error at the end of dock, as the arm realizes it (FK of the IK joints at
    the trunk's planned pose), and how far the trunk walked by then."""
    plan, report = motion.plan, motion.report
    dock = next(p for p in plan.end_effector.phases if p.name == "dock")
    index = int(np.argmin(np.abs(np.array(report.times) - dock.t1)))
    sample = plan.sample(report.times[index])
    ee_p, ee_r = planner.model.ee_pose_in_world(
        sample.trunk.position, sample.trunk.rotation, report.arm_joint_positions[index]
    )
    walked = float(np.linalg.norm(sample.trunk.position[:2] - plan.sample(plan.t0).trunk.position[:2]))
    return float(np.linalg.norm(ee_p - target_p)), angle_between(ee_r, target_r), walked, dock


@pytest.mark.parametrize(
    ("case", "walk"),
    [
        (WALL, None),
        (WALL, [0.015, 0.0, 0.0]),
        (CEILING, None),
        (CEILING_WALKING, [0.01, 0.0, 0.0]),
        (FLOOR, None),
        (FLOOR, [0.01, 0.0, 0.0]),
    ],
    ids=["wall", "wall-walking", "ceiling", "ceiling-walking", "floor", "floor-walking"],
)
def test_each_task_docks_within_tolerance_in_odom(planner, case, walk, assert_c2, sample_plan) -> None:
    task, target_p, target_r = case
    start = planner.standing_start(0.0, 0.0, 0.0, 0.0)
    motion = planner.plan_installation(
        start, task, target_p, target_r, 100.0, None if walk is None else np.array(walk), keep_samples=True
    )
    position_error, orientation_error, walked, dock = docking_errors(planner, motion, target_p, target_r)
    print(
        f"{task.name.lower()} walk={walk}: docking error {position_error * 1000:.2f} mm, "
        f"{math.degrees(orientation_error):.3f} deg, trunk walked {walked:.3f} m, "
        f"min margin {motion.report.min_stability_margin:.3f} m, "
        f"arm limit margin {motion.report.min_arm_limit_margin:.3f} rad"
    )
    assert position_error <= dock.position_tolerance
    assert orientation_error <= dock.orientation_tolerance
    if walk is not None:
        assert walked >= 0.1  # the trunk really walked while the arm held the plan in odom
    assert motion.report.min_stability_margin >= planner.config.stability.margin
    assert [p.name for p in motion.plan.end_effector.phases] == list(PHASE_NAMES)
    assert_c2(sample_plan(motion.plan, t_extra=0.0))


def test_phases_switch_suction_and_payload_and_dock_slowly(planner) -> None:
    task, target_p, target_r = WALL
    motion = planner.plan_installation(planner.standing_start(0.0, 0.0, 0.0, 0.0), task, target_p, target_r, 80.0)
    phases = {p.name: p for p in motion.plan.end_effector.phases}
    for name in ("pick", "lift", "approach", "align", "dock"):
        assert phases[name].suction_on and phases[name].payload_mass == 80.0
    for name in ("release", "retract"):
        assert not phases[name].suction_on and phases[name].payload_mass == 0.0
    dock_speed = max(
        np.linalg.norm(phases["dock"].segment.evaluate(t)[2])
        for t in np.linspace(phases["dock"].t0, phases["dock"].t1, 50)
    )
    approach_speed = max(
        np.linalg.norm(phases["approach"].segment.evaluate(t)[2])
        for t in np.linspace(phases["approach"].t0, phases["approach"].t1, 50)
    )
    assert dock_speed < 0.02 and dock_speed < approach_speed / 2.0
    # each phase boundary is at rest in odom, and each phase has its tolerance and timeout
    for phase in phases.values():
        assert np.linalg.norm(phase.segment.evaluate(phase.t1)[2]) < 1e-12
        assert phase.timeout >= phase.t1 - phase.t0


def test_a_target_out_of_reach_is_refused_with_the_phase_and_the_error(planner) -> None:
    task, _, target_r = WALL
    with pytest.raises(UnreachableGoalError, match="outside the arm's workspace") as error:
        planner.plan_installation(
            planner.standing_start(0.0, 0.0, 0.0, 0.0), task, np.array([4.0, 0.0, 1.6]), target_r, 100.0
        )
    assert "phase" in error.value.reason and "mm" in error.value.reason


def test_a_target_that_does_not_suit_the_task_is_refused(planner) -> None:
    with pytest.raises(InfeasibleGoalError, match="must point up"):
        planner.plan_installation(
            planner.standing_start(0.0, 0.0, 0.0, 0.0), TaskType.CEILING, np.array([1.5, 0.0, 3.2]), np.eye(3), 100.0
        )
    with pytest.raises(InfeasibleGoalError, match="panel mass"):
        planner.plan_installation(planner.standing_start(0.0, 0.0, 0.0, 0.0), *WALL, 150.0)


def test_walking_sideways_with_a_vertical_panel_is_refused_for_the_missing_wrist_yaw(planner) -> None:
    """Known limit of the arm (no wrist yaw): ee_link's x stays in the slew plane."""
    with pytest.raises(UnreachableGoalError, match="outside the arm's workspace"):
        planner.plan_installation(planner.standing_start(0.0, 0.0, 0.0, 0.0), *WALL, 100.0, np.array([0.0, 0.05, 0.0]))


def test_the_panel_angle_changes_by_ten_degrees_while_walking(planner, assert_c2, sample_plan) -> None:
    start = planner.standing_start(0.0, 0.0, 0.0, 0.0)
    change = np.array([0.0, math.radians(10.0), 0.0])  # tilt the panel normal down by 10 deg
    motion = planner.plan_adjustment(start, change, 8.0, 100.0, np.array([0.02, 0.0, 0.0]), keep_samples=True)
    plan, report = motion.plan, motion.report
    ee0 = plan.sample(plan.t0).end_effector
    end = plan.sample(plan.end_effector.t1)
    assert angle_between(ee0.rotation, end.end_effector.rotation) == pytest.approx(math.radians(10.0), abs=1e-9)
    np.testing.assert_allclose(end.end_effector.position, ee0.position, atol=1e-12)  # held in odom
    index = int(np.argmin(np.abs(np.array(report.times) - plan.end_effector.t1)))
    sample = plan.sample(report.times[index])
    ee_p, ee_r = planner.model.ee_pose_in_world(
        sample.trunk.position, sample.trunk.rotation, report.arm_joint_positions[index]
    )
    assert np.linalg.norm(ee_p - ee0.position) <= 1e-3
    assert np.linalg.norm(pin.log3(ee_r.T @ end.end_effector.rotation)) <= 2e-3
    assert np.linalg.norm(sample.trunk.position[:2] - start.trunk.position[:2]) >= 0.1
    assert_c2(sample_plan(plan, t_extra=0.0))
