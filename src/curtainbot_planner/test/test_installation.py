"""Installation plans: each task reaches its target pose in odom within the docking
tolerance, also while the trunk walks (towards the facade and along it), with the arm (IK)
holding the plan; infeasible targets are refused with the reason; the panel's angle is
adjusted while walking along the facade."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from curtainbot_planner.exceptions import InfeasibleGoalError, UnreachableGoalError
from curtainbot_planner.installation_task import TaskType
from curtainbot_planner.planner_config import INSTALL_PHASES, PHASE_NAMES
from curtainbot_planner.rotations import angle_between, rotation_from_rpy

pytestmark = pytest.mark.timeout(90)

# Targets inside the arm's workspace (see the README: the arm's reach per panel orientation).
WALL = (TaskType.WALL, np.array([2.5, 0.0, 1.6]), rotation_from_rpy(0.0, 0.0, 0.0))
CEILING = (TaskType.CEILING, np.array([1.2, 0.0, 3.4]), rotation_from_rpy(0.0, -math.pi / 2.0, 0.0))
FLOOR = (TaskType.FLOOR, np.array([1.3, 0.0, 0.1]), rotation_from_rpy(0.0, math.pi / 2.0, 0.0))
CEILING_WALKING = (TaskType.CEILING, np.array([1.3, 0.0, 3.4]), CEILING[2])
# walking towards it through the transfer phase too, the trunk ends 15 mm nearer: 1.3 m leaves the retract
# out of reach (by 4 mm), 1.4 m keeps a 0.09 rad joint margin
FLOOR_WALKING = (TaskType.FLOOR, np.array([1.4, 0.0, 0.1]), FLOOR[2])
ALONG_FACADE = 0.05  # [m/s] the trunk speed along the facade while installing a wall panel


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
        (FLOOR_WALKING, [0.01, 0.0, 0.0]),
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
    assert [p.name for p in motion.plan.end_effector.phases] == list(INSTALL_PHASES)
    assert_c2(sample_plan(motion.plan, t_extra=0.0))


def tracking_along_the_facade(planner, motion, phases: tuple[str, ...]) -> dict[str, np.ndarray]:
    """Per kept sample of `phases`: the FK of the plan's arm IK against the ee_link target
    (position [m], orientation [rad]), the trunk's velocity in odom and the arm joints."""
    plan, report = motion.plan, motion.report
    spans = [(p.t0, p.t1) for p in plan.end_effector.phases if p.name in phases]
    rows = {"position": [], "orientation": [], "trunk_velocity": [], "arm_q": [], "target_rotation": []}
    for t, arm_q in zip(report.times, report.arm_joint_positions):
        if not any(t0 <= t <= t1 for t0, t1 in spans):
            continue
        sample = plan.sample(t)
        ee_p, ee_r = planner.model.ee_pose_in_world(sample.trunk.position, sample.trunk.rotation, arm_q)
        rows["position"].append(np.linalg.norm(ee_p - sample.end_effector.position))
        rows["orientation"].append(angle_between(ee_r, sample.end_effector.rotation))
        rows["trunk_velocity"].append(sample.trunk.velocity)
        rows["arm_q"].append(arm_q)
        rows["target_rotation"].append(sample.end_effector.rotation)
    return {key: np.array(value) for key, value in rows.items()}


@pytest.mark.parametrize(
    ("target_x", "start_y", "speed"),
    [(2.5, -0.5, ALONG_FACADE), (2.4, 0.7, -ALONG_FACADE), (2.3, -0.6, 0.06)],
    ids=["left", "right", "left-faster"],
)
def test_a_wall_panel_is_held_square_to_the_facade_while_the_trunk_walks_along_it(
    planner, target_x, start_y, speed, assert_c2, sample_plan
) -> None:
    """The facade runs along odom y (panel normal +x): the wrist yaw (manip_2) turns against
    the slew (arm_1) so that the panel stays at its target in odom while the trunk walks
    sideways at >= 0.05 m/s through approach, align and dock."""
    target_p, target_r = np.array([target_x, 0.0, 1.6]), np.eye(3)
    start = planner.standing_start(0.0, 0.0, start_y, 0.0)
    motion = planner.plan_installation(
        start, TaskType.WALL, target_p, target_r, 100.0, np.array([0.0, speed, 0.0]), keep_samples=True
    )
    track = tracking_along_the_facade(planner, motion, ("approach", "align", "dock"))
    position_error, orientation_error, walked, dock = docking_errors(planner, motion, target_p, target_r)
    along = track["trunk_velocity"][:, 1] * math.copysign(1.0, speed)
    q = track["arm_q"]
    rms_position = math.sqrt(np.mean(track["position"] ** 2))
    print(
        f"along the facade at {speed:+.2f} m/s: docking error {position_error * 1e6:.1f} um, "
        f"{math.degrees(orientation_error):.5f} deg; FK vs target in approach..dock: max "
        f"{track['position'].max() * 1e6:.1f} um / {math.degrees(track['orientation'].max()):.5f} deg, "
        f"RMS {rms_position * 1e6:.1f} um; trunk speed along >= {along.min():.4f} m/s, walked {walked:.3f} m; "
        f"manip_2 {q[:, 4].min():+.3f}..{q[:, 4].max():+.3f} rad, arm_1 {q[:, 0].min():+.3f}..{q[:, 0].max():+.3f}; "
        f"margins: stability {motion.report.min_stability_margin:.3f} m, arm limits "
        f"{motion.report.min_arm_limit_margin:.3f} rad"
    )
    assert along.min() >= abs(speed) - 1e-9  # walking along the facade all through approach .. dock
    assert np.abs(track["trunk_velocity"][:, 0]).max() < 1e-9  # not towards it
    assert rms_position <= 0.005
    assert track["position"].max() <= planner.config.arm.ik_position_tolerance
    assert track["orientation"].max() <= min(math.radians(0.5), planner.config.arm.ik_orientation_tolerance)
    assert position_error <= dock.position_tolerance and orientation_error <= dock.orientation_tolerance
    # align and dock hold the panel square to the facade while the slew turns with the walk
    square = tracking_along_the_facade(planner, motion, ("align", "dock"))
    # (align starts where the approach's joint-space transfer really ends: within the IK tolerance)
    held = max(angle_between(r, target_r) for r in square["target_rotation"])
    assert held <= planner.config.arm.ik_orientation_tolerance
    assert np.ptp(q[:, 0]) > 0.3  # arm_1 slews with the walk ...
    assert np.abs(q[:, 0] + q[:, 4]).max() < 0.05  # ... and manip_2 turns against it
    assert walked >= 0.75  # by the end of dock
    assert motion.report.min_stability_margin >= planner.config.stability.margin
    assert_c2(sample_plan(motion.plan, t_extra=0.0))


def test_phases_switch_suction_and_payload_and_dock_slowly(planner) -> None:
    task, target_p, target_r = WALL
    motion = planner.plan_installation(planner.standing_start(0.0, 0.0, 0.0, 0.0), task, target_p, target_r, 80.0)
    phases = {p.name: p for p in motion.plan.end_effector.phases}
    for name in ("pick", "lift", "approach", "align", "dock"):
        assert phases[name].suction_on and phases[name].payload_mass == 80.0
    assert phases["transfer"].suction_on and phases["transfer"].payload_mass == 80.0  # ramping to 0
    assert phases["transfer"].payload_at(phases["transfer"].t1) == 0.0
    assert phases["release"].suction_on and phases["release"].payload_mass == 0.0  # the gate lets go
    assert not phases["retract"].suction_on and phases["retract"].payload_mass == 0.0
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


@pytest.mark.parametrize("axis", [(0.0, 0.0, 1.0), (0.0, 1.0, 0.0), (1.0, 0.0, 0.0)], ids=["yaw", "tilt", "roll"])
def test_the_panel_angle_is_adjusted_by_ten_degrees_while_walking_along_the_facade(
    planner, axis, assert_c2, sample_plan
) -> None:
    """The commanded angle change is turned in the adjust phase at the approach standoff,
    the panel's position held in odom while the trunk walks along the facade; the panel
    then docks at the target orientation."""
    target_p, target_r = np.array([2.4, 0.0, 1.6]), np.eye(3)
    change = math.radians(10.0) * np.array(axis)
    start = planner.standing_start(0.0, 0.0, -0.7, 0.0)
    motion = planner.plan_installation(
        start,
        TaskType.WALL,
        target_p,
        target_r,
        100.0,
        np.array([0.0, ALONG_FACADE, 0.0]),
        keep_samples=True,
        angle_adjustment=change,
    )
    plan = motion.plan
    assert [p.name for p in plan.end_effector.phases] == list(PHASE_NAMES)
    adjust = next(p for p in plan.end_effector.phases if p.name == "adjust")
    before, after = plan.sample(adjust.t0).end_effector, plan.sample(adjust.t1).end_effector
    # the approach (a joint-space transfer) ends within the IK tolerance of its end pose,
    # exp(-change) target_r at the standoff; adjust starts there exactly
    tolerance = planner.config.arm.ik_orientation_tolerance
    np.testing.assert_allclose(pin.log3(after.rotation @ before.rotation.T), change, atol=tolerance)  # in odom
    assert angle_between(after.rotation, target_r) < 1e-9
    standoff = target_p - planner.config.task.approach_standoff * target_r[:, 0]
    for t in np.linspace(adjust.t0, adjust.t1, 21):  # held in odom at the standoff
        offset = np.linalg.norm(plan.sample(t).end_effector.position - standoff)
        assert offset <= planner.config.arm.ik_position_tolerance
    np.testing.assert_allclose(after.position, standoff, atol=1e-12)
    track = tracking_along_the_facade(planner, motion, ("adjust",))
    rms_position = math.sqrt(np.mean(track["position"] ** 2))
    rms_orientation = math.sqrt(np.mean(track["orientation"] ** 2))
    position_error, orientation_error, _, dock = docking_errors(planner, motion, target_p, target_r)
    q = track["arm_q"]
    print(
        f"adjust {np.degrees(change).round(1).tolist()} deg while walking: FK vs target RMS "
        f"{rms_position * 1e6:.1f} um, {math.degrees(rms_orientation):.5f} deg; docking error "
        f"{position_error * 1e6:.1f} um, {math.degrees(orientation_error):.5f} deg; trunk speed along >= "
        f"{track['trunk_velocity'][:, 1].min():.4f} m/s; manip_1..3 in adjust {q[:, 3:].min(axis=0).round(3)} .. "
        f"{q[:, 3:].max(axis=0).round(3)} rad; margins: stability {motion.report.min_stability_margin:.3f} m, "
        f"arm limits {motion.report.min_arm_limit_margin:.3f} rad"
    )
    assert track["trunk_velocity"][:, 1].min() >= ALONG_FACADE - 1e-9
    assert rms_position <= 0.005 and rms_orientation <= math.radians(0.5)
    assert track["position"].max() <= planner.config.arm.ik_position_tolerance
    assert position_error <= dock.position_tolerance and orientation_error <= dock.orientation_tolerance
    assert motion.report.min_stability_margin >= planner.config.stability.margin
    assert_c2(sample_plan(plan, t_extra=0.0))


def test_an_angle_adjustment_of_half_a_turn_or_a_non_finite_one_is_refused(planner) -> None:
    start = planner.standing_start(0.0, 0.0, 0.0, 0.0)
    with pytest.raises(InfeasibleGoalError, match="below 180 deg"):
        planner.plan_installation(start, *WALL, 100.0, angle_adjustment=np.array([0.0, 0.0, math.pi]))
    with pytest.raises(InfeasibleGoalError, match="not finite"):
        planner.plan_installation(start, *WALL, 100.0, angle_adjustment=np.array([0.0, math.nan, 0.0]))


def test_a_panel_turned_past_the_wrist_yaw_is_refused(planner) -> None:
    """A vertical panel facing along the facade (90 deg from straight ahead) needs more
    than manip_2's +-0.9 rad on top of the slew: refused with the phase."""
    target_r = rotation_from_rpy(0.0, 0.0, math.pi / 2.0)
    with pytest.raises(UnreachableGoalError, match="outside the arm's workspace"):
        planner.plan_installation(
            planner.standing_start(0.0, 0.0, 0.0, 0.0), TaskType.WALL, np.array([2.3, 0.0, 1.6]), target_r, 100.0
        )
