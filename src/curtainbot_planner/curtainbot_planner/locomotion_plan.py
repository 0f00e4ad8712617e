"""A locomotion plan: the trunk trajectory, the gait's swings and the footholds they land on.

Built from a trunk trajectory and a gait: every swing the gait schedules is aimed at the
foothold the trunk plan calls for (see `footholds`), a swing too short to matter is left
out (the leg stays in stance), and the gait runs one more cycle after the trunk stops so
that every foot settles on its nominal foothold under the final pose. Swings in progress
when the plan starts (a re-plan on cmd_vel, a smooth stop) are kept as they are.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from curtainbot_planner.footholds import footholds_in_world
from curtainbot_planner.gait import LEG_COUNT, TIME_EPSILON, Gait
from curtainbot_planner.swing_trajectory import SwingTrajectory
from curtainbot_planner.trunk_planner import TrunkTrajectory


@dataclass(frozen=True)
class FootState:
    """One foot-frame target in odom."""

    position: np.ndarray  # [m]
    velocity: np.ndarray  # [m/s]
    acceleration: np.ndarray  # [m/s^2]
    in_contact: bool


@dataclass
class LegSchedule:
    """Stance positions between swings of one leg: swings[k] lifts off stance_positions[k]."""

    initial_position: np.ndarray
    swings: list[SwingTrajectory] = field(default_factory=list)

    def evaluate(self, t: float) -> FootState:
        position = self.initial_position
        zero = np.zeros(3)
        for swing in self.swings:
            if t < swing.t_lift:
                break
            if t < swing.t_touch - TIME_EPSILON:
                p, v, a = swing.evaluate(t)
                return FootState(p, v, a, False)
            position = swing.touch_position
        return FootState(position.copy(), zero, zero, True)

    def position_after(self, t: float) -> np.ndarray:
        """Where the foot stands (or will stand) after every swing lifting off before t."""
        position = self.initial_position
        for swing in self.swings:
            if swing.t_lift < t:
                position = swing.touch_position
        return position


class LocomotionPlan:
    """Trunk trajectory plus the six legs' schedules; `t_end` when all feet have settled."""

    def __init__(self, trunk: TrunkTrajectory, legs: list[LegSchedule], t_end: float, gait: Gait) -> None:
        self.trunk = trunk
        self.legs = legs
        self.t_end = t_end
        self.gait = gait

    @property
    def t0(self) -> float:
        return self.trunk.t0

    def feet(self, t: float) -> list[FootState]:
        return [leg.evaluate(t) for leg in self.legs]

    def swings(self) -> list[SwingTrajectory]:
        return [s for leg in self.legs for s in leg.swings]


def build_locomotion_plan(
    trunk: TrunkTrajectory,
    gait: Gait,
    initial_feet: list[np.ndarray],
    nominal_in_heading: np.ndarray,
    ground_height: float,
    step_height: float,
    skip_step_below: float,
    swings_in_progress: dict[int, SwingTrajectory] | None = None,
    t_motion_end: float | None = None,
) -> LocomotionPlan:
    """Schedule the gait's swings over the trunk motion and one settling cycle after it.

    `initial_feet` are the six foot-frame positions [m] in odom at the plan's start (for a
    leg in `swings_in_progress`, its touch-down point). `t_motion_end` [s] is when the
    trunk has come to rest (default: the end of the trunk trajectory).
    """
    swings_in_progress = swings_in_progress or {}
    t_start = trunk.t0
    t_rest = trunk.t1 if t_motion_end is None else t_motion_end
    t_settle = t_rest + gait.cycle_time
    legs: list[LegSchedule] = []
    t_end = t_rest
    for leg in range(LEG_COUNT):
        schedule = LegSchedule(np.asarray(initial_feet[leg], dtype=float))
        current = schedule.initial_position
        t_free = t_start
        if leg in swings_in_progress:
            swing = swings_in_progress[leg]
            schedule.initial_position = swing.lift_position
            schedule.swings.append(swing)
            current, t_free = swing.touch_position, swing.t_touch
            t_end = max(t_end, swing.t_touch)
        for interval in gait.swing_intervals(leg, t_free, t_settle):
            t_aim = min(interval.t_touch + gait.stance_duration / 2.0, t_rest)
            state = trunk.evaluate(t_aim)
            target = footholds_in_world(nominal_in_heading, state.position[:2], state.yaw, ground_height)[leg]
            if np.linalg.norm(target - current) < skip_step_below:
                continue
            schedule.swings.append(
                SwingTrajectory(leg, interval.t_lift, interval.t_touch, current.copy(), target, step_height)
            )
            current = target
            t_end = max(t_end, interval.t_touch)
        legs.append(schedule)
    return LocomotionPlan(trunk, legs, t_end, gait)
