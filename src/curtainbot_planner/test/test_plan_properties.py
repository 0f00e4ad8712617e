"""Properties of whole plans over gait parameters and commands (hypothesis).

For every plan: never fewer than three stance feet, the stability margin held and every
foot within reach at every sample (the validator raises otherwise, and its report is
re-checked here), every target C2-continuous (numerically), every swing clearing the
ground by the step height, stance feet still, and the plan ending at rest on the goal.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from curtainbot_planner.exceptions import UnstablePlanError
from curtainbot_planner.gait import minimum_duty_factor
from curtainbot_planner.motion_planner import MotionPlanner
from curtainbot_planner.planner_config import GaitConfig, PlannerConfig, StabilityConfig

pytestmark = pytest.mark.timeout(100)


@st.composite
def gaits(draw) -> GaitConfig:
    """Each pattern with duty factors from the one where no two swings of the pattern's
    sequence overlap (tripod 1/2, ripple 2/3, wave 5/6) up to a slower gait."""
    pattern = draw(st.sampled_from(["tripod", "ripple", "wave"]))
    low = {"tripod": 0.5, "ripple": 2.0 / 3.0, "wave": 5.0 / 6.0}[pattern]
    assert low >= minimum_duty_factor(pattern)
    return GaitConfig(
        pattern=pattern,
        cycle_time=draw(st.floats(1.0, 1.6)) / (1.0 - low),  # swings of 1 to 1.6 s
        duty_factor=draw(st.floats(low + 1e-6, low + 0.08)),
        step_height=draw(st.floats(0.05, 0.15)),
        stride=draw(st.floats(0.2, 0.35)),
    )


def check_whole_plan(planner: MotionPlanner, motion, samples, assert_c2) -> None:
    report = motion.report
    config = planner.config
    assert report.samples >= int((motion.plan.t_end - motion.plan.t0) * config.rate)
    assert report.min_stance_count >= 3
    assert report.min_stability_margin >= config.stability.margin
    stance = [s.stance_count for s in samples]
    assert min(stance) >= 3
    assert_c2(samples)
    ground = config.trunk.ground_height + planner.robot.legs[0].foot_radius
    for swing in motion.plan.locomotion.swings():
        times = np.linspace(swing.t_lift, swing.t_touch, 101)
        apex = max(swing.evaluate(t)[0][2] for t in times)
        assert apex - ground >= config.gait.step_height - 1e-9
        assert swing.touch_position[2] == pytest.approx(ground)
    for sample in samples:
        for foot in sample.feet:
            if foot.in_contact:
                assert not foot.velocity.any() and not foot.acceleration.any()
                assert foot.position[2] == pytest.approx(ground)
    # the validator's reach and margin checks are real: rerun them on the samples
    model = planner.model
    for sample in samples[:: max(1, len(samples) // 40)]:
        feet = np.array([f.position for f in sample.feet])
        model.leg_joint_positions(sample.trunk.position, sample.trunk.rotation, feet)  # raises when out of reach
    last = samples[-1]
    assert np.linalg.norm(last.trunk.velocity) < 1e-9 and all(f.in_contact for f in last.feet)


@settings(max_examples=5, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(gait=gaits(), dx=st.floats(-0.5, 0.5), dy=st.floats(-0.3, 0.3), dyaw=st.floats(-0.4, 0.4))
@example(  # found by hypothesis: a 0.45 deg turn planned by the speed limit alone took 0.1 s at 4 rad/s^2
    gait=GaitConfig(pattern="tripod", cycle_time=2.0, duty_factor=0.5625, step_height=0.125, stride=0.25),
    dx=0.0,
    dy=0.0,
    dyaw=0.0078125,
)
def test_walk_plans_hold_every_property(robot, gait, dx, dy, dyaw, assert_c2, sample_plan) -> None:
    planner = MotionPlanner(robot, PlannerConfig(gait=gait))
    start = planner.standing_start(0.0, 1.0, -0.5, 0.3)
    motion = planner.plan_walk_to(start, np.array([1.0 + dx, -0.5 + dy]), 0.3 + dyaw)
    samples = sample_plan(motion.plan)
    check_whole_plan(planner, motion, samples, assert_c2)
    final = samples[-1].trunk
    np.testing.assert_allclose(final.position[:2], [1.0 + dx, -0.5 + dy], atol=1e-9)
    assert final.yaw == pytest.approx(0.3 + dyaw, abs=1e-9)
    if math.hypot(dx, dy) > 0.05:
        assert motion.plan.locomotion.swings(), "a walk must step"


@settings(max_examples=5, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(gait=gaits(), ux=st.floats(-1.0, 1.0), uy=st.floats(-1.0, 1.0), uw=st.floats(-1.0, 1.0))
def test_velocity_command_plans_hold_every_property(robot, gait, ux, uy, uw, assert_c2, sample_plan) -> None:
    planner = MotionPlanner(robot, PlannerConfig(gait=gait))
    v_max, w_max = planner.speed_limits
    command = np.array([ux * v_max, uy * v_max, uw * w_max])
    start = planner.standing_start(0.0, 0.0, 0.0, 0.0)
    motion = planner.plan_velocity(start, command)
    check_whole_plan(planner, motion, sample_plan(motion.plan), assert_c2)
    # the command is followed within the gait's limits: (clamped) cruise velocity reached
    clamped, _ = planner.clamp_velocity(command)
    t_cruise = start.t + planner.config.trunk.ramp_time + 0.5 * planner.config.trunk.velocity_command_horizon
    state = motion.plan.sample(t_cruise).trunk
    np.testing.assert_allclose([*state.velocity[:2], state.angular_velocity[2]], clamped, atol=1e-9)


def test_replanning_a_velocity_command_midway_keeps_the_targets_continuous(planner, assert_c2) -> None:
    start = planner.standing_start(0.0, 0.0, 0.0, 0.0)
    first = planner.plan_velocity(start, np.array([0.1, 0.0, 0.0])).plan
    t_switch = 3.37  # mid-swing of the first tripod
    second = planner.plan_velocity(
        planner.start_from(first, t_switch, start.arm_joint_positions), np.array([0.0, 0.08, 0.05])
    )
    assert any(not f.in_contact for f in first.sample(t_switch).feet)
    times = np.arange(0.0, second.plan.t_end, 0.01)
    samples = [(first if t < t_switch else second.plan).sample(float(t)) for t in times]
    assert_c2(samples)


def test_an_unstable_plan_is_refused_with_the_reason(robot) -> None:
    planner = MotionPlanner(robot, PlannerConfig(stability=StabilityConfig(margin=0.9)))
    with pytest.raises(UnstablePlanError, match="margin"):
        planner.plan_walk_to(planner.standing_start(0.0, 0.0, 0.0, 0.0), np.array([0.5, 0.0]), 0.0)


def test_a_stop_decelerates_without_a_step(planner, assert_c2) -> None:
    start = planner.standing_start(0.0, 0.0, 0.0, 0.0)
    walk = planner.plan_walk_to(start, np.array([2.0, 0.0]), 0.0).plan
    t_stop = 6.21
    stop = planner.plan_stop(walk, t_stop, start.arm_joint_positions)
    times = np.arange(0.0, stop.t_end + 0.5, 0.01)
    samples = [(walk if t < t_stop else stop).sample(float(t)) for t in times]
    assert_c2(samples)
    assert np.linalg.norm(samples[-1].trunk.velocity) < 1e-9
    assert samples[-1].trunk.position[0] < 2.0 - 0.3  # it stopped short of the goal
    planner.validate(stop, start.arm_joint_positions)
