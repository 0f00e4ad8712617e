"""Periodic gaits of the hexapod: tripod, ripple and wave.

A gait gives each leg a lift-off phase offset in [0, 1) of the cycle; a leg swings for
(1 - duty_factor) of the cycle from its offset and is in stance the rest of the time.
Legs are indexed 0..5 for leg1..leg6 (leg1 front-right, counter-clockwise from above):
leg1 (-30 deg), leg2 (30 deg), leg3 (90 deg, left), leg4 (150 deg), leg5 (-150 deg),
leg6 (-90 deg, right).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from curtainbot_planner.exceptions import PlannerConfigError
from curtainbot_planner.planner_config import GAIT_PATTERNS, GaitConfig

LEG_COUNT = 6
TIME_EPSILON = 1e-9  # [s] a touch-down and a lift-off this close count as simultaneous

# Lift-off offsets [fraction of the cycle] of leg1..leg6.
PHASE_OFFSETS = {
    # Two alternating tripods {leg1, leg3, leg5} and {leg2, leg4, leg6}.
    "tripod": (0.0, 0.5, 0.0, 0.5, 0.0, 0.5),
    # Each side steps back to front a third of a cycle apart; the sides half a cycle apart.
    # Right: leg5 0, leg6 1/3, leg1 2/3. Left: leg4 1/2, leg3 5/6, leg2 1/6.
    "ripple": (2.0 / 3.0, 1.0 / 6.0, 5.0 / 6.0, 0.5, 0.0, 1.0 / 3.0),
    # One leg at a time, right side back to front, then the left side back to front.
    "wave": (2.0 / 6.0, 5.0 / 6.0, 4.0 / 6.0, 3.0 / 6.0, 0.0, 1.0 / 6.0),
}


@dataclass(frozen=True)
class SwingInterval:
    leg: int  # 0..5
    t_lift: float  # [s]
    t_touch: float  # [s]


class Gait:
    """Stance / swing schedule of one gait pattern, started at `t_start` [s]."""

    def __init__(self, config: GaitConfig, t_start: float = 0.0) -> None:
        if config.pattern not in PHASE_OFFSETS:
            raise PlannerConfigError(f"gait pattern {config.pattern!r} is not one of {list(GAIT_PATTERNS)}")
        self.config = config
        self.t_start = float(t_start)
        self.offsets = np.asarray(PHASE_OFFSETS[config.pattern])
        self.cycle_time = config.cycle_time
        self.swing_duration = (1.0 - config.duty_factor) * config.cycle_time  # [s]
        self.stance_duration = config.duty_factor * config.cycle_time  # [s]
        if self.min_stance_count() < 3:
            raise PlannerConfigError(
                f"gait {config.pattern!r} with duty factor {config.duty_factor:.3f} leaves only "
                f"{self.min_stance_count()} feet on the ground; the minimum duty factor is "
                f"{minimum_duty_factor(config.pattern):.3f}"
            )

    def swing_fraction(self, leg: int, t: float) -> float | None:
        """Progress [0, 1) of leg's swing at time t, or None when the leg is in stance."""
        phase = ((t - self.t_start) / self.cycle_time - self.offsets[leg]) % 1.0
        swing = 1.0 - self.config.duty_factor
        return phase / swing if phase < swing - TIME_EPSILON / self.cycle_time else None

    def in_stance(self, leg: int, t: float) -> bool:
        return self.swing_fraction(leg, t) is None

    def swing_intervals(self, leg: int, t_from: float, t_to: float) -> list[SwingInterval]:
        """Swings of `leg` that lift off in [t_from, t_to)."""
        first = math.ceil((t_from - self.t_start) / self.cycle_time - self.offsets[leg] - 1e-9)
        intervals = []
        k = first
        while True:
            t_lift = self.t_start + (k + self.offsets[leg]) * self.cycle_time
            if t_lift >= t_to:
                return intervals
            intervals.append(SwingInterval(leg, t_lift, t_lift + self.swing_duration))
            k += 1

    def min_stance_count(self) -> int:
        """Fewest feet in stance at any instant of the cycle."""
        return stance_count_minimum(self.offsets, self.config.duty_factor)


def stance_count_minimum(offsets: np.ndarray, duty_factor: float) -> int:
    """Fewest feet in stance over a cycle (swing intervals are half-open [lift, touch))."""
    swing = 1.0 - duty_factor
    events = sorted({float(o % 1.0) for o in offsets} | {float((o + swing) % 1.0) for o in offsets})
    probes = [(a + b) / 2.0 for a, b in zip(events, [*events[1:], events[0] + 1.0])] + events
    worst = LEG_COUNT
    for probe in probes:
        swinging = sum(1 for o in offsets if (probe - o) % 1.0 < swing - 1e-12)
        worst = min(worst, LEG_COUNT - swinging)
    return worst


def minimum_duty_factor(pattern: str) -> float:
    """Smallest duty factor that keeps at least three feet on the ground (bisection)."""
    offsets = np.asarray(PHASE_OFFSETS[pattern])
    low, high = 0.0, 1.0
    for _ in range(40):
        middle = (low + high) / 2.0
        low, high = (low, middle) if stance_count_minimum(offsets, middle) >= 3 else (middle, high)
    return high
