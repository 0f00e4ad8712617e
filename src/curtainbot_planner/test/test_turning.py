"""Fixed-point turning: 360 degrees back to the start, footholds re-planned every step."""

from __future__ import annotations

import math

import numpy as np
import pytest

from curtainbot_planner.exceptions import InfeasibleGoalError
from curtainbot_planner.footholds import footholds_in_world


@pytest.mark.timeout(60)
def test_a_full_turn_ends_where_it_started_heading_within_one_degree(planner, assert_c2) -> None:
    x0, y0, yaw0 = 0.4, -0.3, 0.2
    start = planner.standing_start(0.0, x0, y0, yaw0)
    motion = planner.plan_turn(start, 2.0 * math.pi, keep_samples=True)
    plan = motion.plan
    assert motion.report.min_stance_count >= 3
    assert motion.report.min_stability_margin >= planner.config.stability.margin
    samples = [plan.sample(float(t)) for t in np.arange(plan.t0, plan.t_end + 0.5, 0.01)]
    assert_c2(samples)
    final = samples[-1].trunk
    drift = max(np.hypot(s.trunk.position[0] - x0, s.trunk.position[1] - y0) for s in samples)
    heading_error = final.yaw - (yaw0 + 2.0 * math.pi)
    print(
        f"360 deg turn: {plan.t_end:.1f} s, drift {drift * 1000:.3f} mm, "
        f"heading error {math.degrees(heading_error):.2e} deg, "
        f"min margin {motion.report.min_stability_margin:.3f} m"
    )
    assert drift <= planner.config.turn.drift_tolerance
    assert abs(heading_error) <= math.radians(1.0)
    assert np.linalg.norm(final.position[:2] - [x0, y0]) <= 1e-9
    # the trunk went all the way round (not zero turn): yaw is monotonic and spans 2 pi
    yaws = np.array([s.trunk.yaw for s in samples])
    assert np.all(np.diff(yaws) >= -1e-12) and yaws[-1] - yaws[0] == pytest.approx(2.0 * math.pi)
    # every foot ends on its nominal foothold under the final pose: the stance closed up
    final_feet = np.array([f.position for f in samples[-1].feet])
    expected = footholds_in_world(planner.nominal, final.position[:2], final.yaw, planner.config.trunk.ground_height)
    assert np.max(np.linalg.norm(final_feet - expected, axis=1)) <= planner.config.gait.skip_step_below


def test_footholds_are_replanned_from_the_trunk_plan_at_every_step(planner) -> None:
    start = planner.standing_start(0.0, 0.0, 0.0, 0.0)
    plan = planner.plan_turn(start, 1.2).plan
    gait = plan.locomotion.gait
    trunk = plan.locomotion.trunk
    swings = plan.locomotion.swings()
    assert len(swings) >= 12  # every leg steps repeatedly
    for swing in swings:
        t_aim = min(swing.t_touch + gait.stance_duration / 2.0, trunk.t1)
        state = trunk.evaluate(t_aim)
        expected = footholds_in_world(
            planner.nominal, state.position[:2], state.yaw, planner.config.trunk.ground_height
        )
        np.testing.assert_allclose(swing.touch_position, expected[swing.leg], atol=1e-12)


@pytest.mark.parametrize("angle", [-0.7, 0.05])
def test_turns_either_way_and_small_ones_end_on_the_commanded_heading(planner, angle: float) -> None:
    start = planner.standing_start(0.0, 0.0, 0.0, 1.0)
    plan = planner.plan_turn(start, angle).plan
    final = plan.sample(plan.t_end).trunk
    assert final.yaw == pytest.approx(1.0 + angle, abs=1e-9)
    peak_rate = max(abs(plan.sample(float(t)).trunk.angular_velocity[2]) for t in np.arange(0.0, plan.t_end, 0.05))
    assert peak_rate <= planner.speed_limits[1] + 1e-9


def test_a_nonsense_angle_is_refused_with_the_reason(planner) -> None:
    start = planner.standing_start(0.0, 0.0, 0.0, 0.0)
    with pytest.raises(InfeasibleGoalError, match="turn angle"):
        planner.plan_turn(start, math.nan)
