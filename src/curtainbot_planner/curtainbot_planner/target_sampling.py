"""Whole-body plans and their samples: what the node publishes at the planner's rate.

A `WholeBodyPlan` combines a locomotion plan (trunk, feet) with an end-effector plan
(phased, held in odom) or a carried end-effector. `sample(t)` returns every target with
position, velocity and acceleration (the WBC's feed-forward); `sample_times` gives the
sampling instants at the planner's rate (default 100 Hz).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from curtainbot_planner.end_effector_plan import CarriedEndEffector, EndEffectorPlan, EndEffectorState
from curtainbot_planner.locomotion_plan import FootState, LocomotionPlan
from curtainbot_planner.trunk_planner import TrunkState


@dataclass(frozen=True)
class PlanSample:
    t: float  # [s] plan time
    trunk: TrunkState
    feet: list[FootState]  # leg1..leg6
    end_effector: EndEffectorState

    @property
    def stance_count(self) -> int:
        return sum(1 for f in self.feet if f.in_contact)

    def at_rest(self) -> PlanSample:
        """The same poses with every velocity and acceleration zero: the targets frozen
        while the machine is not following (no feed-forward pulls a held machine on)."""
        zero = np.zeros(3)
        rates = np.zeros((3, 3))
        trunk = dataclasses.replace(
            self.trunk,
            velocity=zero,
            angular_velocity=zero,
            acceleration=zero,
            angular_acceleration=zero,
            planar_rates=np.vstack([self.trunk.planar_rates[0], rates[1:]]),
            posture_rates=np.vstack([self.trunk.posture_rates[0], rates[1:]]),
        )
        feet = [dataclasses.replace(f, velocity=zero, acceleration=zero) for f in self.feet]
        end_effector = dataclasses.replace(
            self.end_effector, velocity=zero, angular_velocity=zero, acceleration=zero, angular_acceleration=zero
        )
        return PlanSample(self.t, trunk, feet, end_effector)


class WholeBodyPlan:
    """Trunk, feet and end-effector targets over [t0, t_end]; holds after t_end."""

    def __init__(
        self, kind: str, locomotion: LocomotionPlan, end_effector: EndEffectorPlan | CarriedEndEffector
    ) -> None:
        self.kind = kind  # "stand", "walk", "turn", "velocity", "install", "stop"
        self.locomotion = locomotion
        self.end_effector = end_effector
        ends = [locomotion.t_end]
        if isinstance(end_effector, EndEffectorPlan):
            ends.append(end_effector.t1)
        self.t_end = max(ends)

    @property
    def t0(self) -> float:
        return self.locomotion.t0

    @property
    def holds_end_effector_in_world(self) -> bool:
        return isinstance(self.end_effector, EndEffectorPlan)

    def sample(self, t: float) -> PlanSample:
        trunk = self.locomotion.trunk.evaluate(t)
        return PlanSample(t, trunk, self.locomotion.feet(t), self.end_effector.evaluate(t, trunk))

    def ended(self, t: float) -> bool:
        return t >= self.t_end

    def progress(self, t: float) -> float:
        span = self.t_end - self.t0
        return 1.0 if span <= 0.0 else float(min(max((t - self.t0) / span, 0.0), 1.0))


def sample_times(t0: float, t1: float, rate: float) -> np.ndarray:
    """Evenly spaced instants [s] at `rate` [Hz] from t0 up to the first at or after t1."""
    count = math.ceil((t1 - t0) * rate - 1e-9) + 1
    return t0 + np.arange(count) / rate
