"""Feedback and result of each goal kind, from the measured state (plain data, no ROS).

One class per action: `TurnProgress` (turn_in_place), `WalkProgress` (walk_to) and
`InstallProgress` (install_panel). The node feeds the measurements it has each feedback
period and turns the plain fields into the action's Feedback and Result messages (the
field names are the messages'); the supervision that decides whether the plan runs is
`goal_supervision`'s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from curtainbot_planner.planner_config import TurnConfig, WalkConfig


@dataclass(frozen=True)
class GoalOutcome:
    """A finished goal measured against its tolerances: the result's fields and a failure
    message (empty on success)."""

    success: bool
    message: str
    fields: dict[str, float]


class TurnProgress:
    """The turned angle integrated from the measured yaw (any size, 2 pi included) and the
    base's largest drift from its start."""

    def __init__(self, angle: float, start_xy: np.ndarray, start_yaw: float, config: TurnConfig) -> None:
        self.angle, self.config = float(angle), config
        self.start_xy = np.asarray(start_xy, dtype=float)[:2].copy()
        self.last_yaw, self.turned, self.drift = float(start_yaw), 0.0, 0.0

    def measure(self, xy: np.ndarray, yaw: float) -> None:
        self.turned += math.remainder(yaw - self.last_yaw, 2.0 * math.pi)
        self.last_yaw = float(yaw)
        self.drift = max(self.drift, float(np.linalg.norm(np.asarray(xy, dtype=float)[:2] - self.start_xy)))

    def feedback(self, progress: float, stability_margin: float) -> dict[str, float]:
        return {"turned_angle": self.turned, "progress": progress, "stability_margin": stability_margin}

    def result(self) -> GoalOutcome:
        heading_error = self.angle - self.turned
        ok = abs(heading_error) <= self.config.final_heading_tolerance and self.drift <= self.config.drift_tolerance
        message = f"heading error {math.degrees(heading_error):.2f} deg, drift {self.drift * 1000:.0f} mm"
        return GoalOutcome(ok, "" if ok else message, {"heading_error": heading_error, "base_drift": self.drift})


class WalkProgress:
    """Distance left along the plan; the final pose error of the measured base."""

    def __init__(self, goal_xy: np.ndarray, goal_yaw: float, config: WalkConfig) -> None:
        self.goal_xy, self.goal_yaw, self.config = np.asarray(goal_xy, dtype=float)[:2], float(goal_yaw), config

    def feedback(self, target_xy: np.ndarray, progress: float, stability_margin: float) -> dict[str, float]:
        remaining = float(np.linalg.norm(self.goal_xy - np.asarray(target_xy, dtype=float)[:2]))
        return {"distance_remaining": remaining, "progress": progress, "stability_margin": stability_margin}

    def result(self, xy: np.ndarray, yaw: float) -> GoalOutcome:
        position_error = float(np.linalg.norm(np.asarray(xy, dtype=float)[:2] - self.goal_xy))
        heading_error = float(math.remainder(self.goal_yaw - yaw, 2.0 * math.pi))
        ok = position_error <= self.config.position_tolerance and abs(heading_error) <= self.config.heading_tolerance
        message = f"position error {position_error:.3f} m, heading error {math.degrees(heading_error):.2f} deg"
        return GoalOutcome(
            ok, "" if ok else message, {"position_error": position_error, "heading_error": heading_error}
        )


@dataclass
class InstallProgress:
    """The measured ee_link error per phase; the result is the error at the release, judged
    by the docking tolerance."""

    dock_position_tolerance: float  # [m]
    dock_orientation_tolerance: float  # [rad]
    release_errors: tuple[float, float] = (math.inf, math.inf)
    phases: list[str] = field(default_factory=list)

    def feedback(
        self, phase: str, progress: float, errors: tuple[float, float], stability_margin: float
    ) -> dict[str, object]:
        if phase and (not self.phases or self.phases[-1] != phase):
            self.phases.append(phase)
        if phase == "release" and math.isfinite(errors[0]):
            self.release_errors = errors
        return {
            "phase": phase,
            "progress": progress,
            "position_error": errors[0],
            "orientation_error": errors[1],
            "stability_margin": stability_margin,
        }

    def result(self, confirmed_release_errors: tuple[float, float] | None = None) -> GoalOutcome:
        """`confirmed_release_errors`: the supervisor's measurement at the release's end (else
        the last one in the release's feedback)."""
        position, orientation = (float(x) for x in (confirmed_release_errors or self.release_errors))
        ok = position <= self.dock_position_tolerance and orientation <= self.dock_orientation_tolerance
        message = (
            f"release error {position * 1000:.1f} mm, {math.degrees(orientation):.2f} deg (docking tolerance "
            f"{self.dock_position_tolerance * 1000:.1f} mm, {math.degrees(self.dock_orientation_tolerance):.2f} deg)"
        )
        return GoalOutcome(
            ok,
            "" if ok else message,
            {"final_position_error": position, "final_orientation_error": orientation},
        )
