"""Fixed-point turning: rotate base_link about its own vertical axis by any angle.

The trunk's position is held while its (unwrapped) yaw ramps up, cruises and ramps down,
so 2 pi is as plain as 0.1 rad; the yaw rate is bounded by the gait's stride at the
outermost foothold. Footholds are re-planned for every step from the trunk plan (see
`footholds`), so each stance is centred on the leg's nominal foothold and the feet never
run out of reach however far the trunk turns. The base drift of the plan is zero by
construction: x and y are constant polynomials.
"""

from __future__ import annotations

import math

from curtainbot_planner.exceptions import InfeasibleGoalError
from curtainbot_planner.planner_config import GaitConfig
from curtainbot_planner.trunk_planner import TrunkState, TrunkTrajectory, plan_trunk_to_pose

MAX_TURN = 8.0 * math.pi  # [rad] a larger request is almost certainly a unit error


def plan_turn_in_place(
    start: TrunkState, t0: float, angle: float, gait: GaitConfig, foot_radius_max: float, ramp_time: float
) -> TrunkTrajectory:
    """Trunk trajectory turning by `angle` [rad] (positive counter-clockwise) about base_link."""
    if not math.isfinite(angle) or abs(angle) > MAX_TURN:
        raise InfeasibleGoalError(f"turn angle {angle!r} rad is not a finite angle within +-{MAX_TURN:.2f} rad")
    xy = start.planar_rates[0][:2]
    return plan_trunk_to_pose(start, t0, xy, start.yaw + angle, gait, foot_radius_max, ramp_time)
