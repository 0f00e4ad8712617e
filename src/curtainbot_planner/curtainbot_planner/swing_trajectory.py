"""Swing-foot trajectories: minimum-jerk from lift-off to touch-down plus a vertical bump.

Horizontally the foot follows a rest-to-rest quintic; vertically the straight quintic
between the two heights plus h * 64 s^3 (1 - s)^3, whose value, slope and curvature vanish
at both ends and which peaks at h at mid-swing. Position, velocity and acceleration are
therefore continuous, and zero velocity and acceleration at lift-off and touch-down join
the swing to the stance phases without a step (C2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from curtainbot_planner.quintic import Quintic


@dataclass(frozen=True)
class SwingTrajectory:
    leg: int  # 0..5
    t_lift: float  # [s]
    t_touch: float  # [s]
    lift_position: np.ndarray  # [m] foot frame in odom at lift-off
    touch_position: np.ndarray  # [m] foot frame in odom at touch-down (the new foothold)
    step_height: float  # [m] apex above the higher of the two end heights

    def __post_init__(self) -> None:
        object.__setattr__(
            self,
            "_base",
            Quintic.rest_to_rest(self.t_lift, self.t_touch - self.t_lift, self.lift_position, self.touch_position),
        )

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Foot position [m], velocity [m/s], acceleration [m/s^2] in odom at t (clamped)."""
        p, v, a = self._base.evaluate(t)  # type: ignore[attr-defined]
        duration = self.t_touch - self.t_lift
        s = min(max((t - self.t_lift) / duration, 0.0), 1.0)
        # the straight part is at the mean height at mid-swing: add half the height difference
        apex = self.step_height + 0.5 * abs(float(self.touch_position[2] - self.lift_position[2]))
        bump = 64.0 * s**3 * (1.0 - s) ** 3
        d_bump = 64.0 * (3.0 * s**2 * (1.0 - s) ** 3 - 3.0 * s**3 * (1.0 - s) ** 2) / duration
        dd_bump = (
            64.0 * (6.0 * s * (1.0 - s) ** 3 - 18.0 * s**2 * (1.0 - s) ** 2 + 6.0 * s**3 * (1.0 - s)) / duration**2
        )
        p, v, a = p.copy(), v.copy(), a.copy()
        p[2] += apex * bump
        v[2] += apex * d_bump
        a[2] += apex * dd_bump
        return p, v, a
