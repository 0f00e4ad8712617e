"""Foot contact from the load each leg carries, with the gait's schedule as a prior: a foot is
in contact when its vertical support force passes a threshold, and the threshold is higher
while the planner has the leg swinging (an early touchdown must carry real load before it
counts) than while it has it standing (a late touchdown counts as soon as the foot takes
load). Hysteresis (off below a fraction of the threshold) keeps a loaded foot from chattering.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ContactThresholds:
    stance_on: float = 800.0  # [N] vertical support force; a stance leg carries 1.3-2.4 kN standing
    swing_on: float = 1500.0  # [N] while the schedule says swing; a swing leg's own weight shows as ~300 N
    off_fraction: float = 0.5  # [-] contact ends below this fraction of the threshold in force

    def validate(self) -> ContactThresholds:
        if not 0.0 < self.stance_on <= self.swing_on:
            raise ValueError(f"contact thresholds: need 0 < stance_on <= swing_on, got {self}")
        if not 0.0 < self.off_fraction < 1.0:
            raise ValueError(f"contact off_fraction must be in (0, 1), got {self.off_fraction}")
        return self


class ContactDetector:
    def __init__(self, thresholds: ContactThresholds, n_feet: int = 6) -> None:
        self.thresholds = thresholds.validate()
        self.in_contact = np.zeros(n_feet, dtype=bool)

    def update(self, vertical_force: np.ndarray, scheduled_stance: np.ndarray | None) -> np.ndarray:
        """vertical_force [N] (up, in odom) per foot; scheduled_stance: the planner's contact
        schedule (None: no schedule, e.g. before the first swing_foot_targets: every leg a stance
        leg). The new contact state (a copy)."""
        t = self.thresholds
        force = np.asarray(vertical_force, dtype=float)
        stance = np.ones_like(self.in_contact) if scheduled_stance is None else np.asarray(scheduled_stance, bool)
        on = np.where(stance, t.stance_on, t.swing_on)
        self.in_contact = np.where(self.in_contact, force > t.off_fraction * on, force > on)
        return self.in_contact.copy()
