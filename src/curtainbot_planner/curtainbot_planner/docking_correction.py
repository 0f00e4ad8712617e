"""The final docking closed on the measured suction frame.

A total station tracks a prism on the suction frame. Where it measures the prism, against
where the nominal model puts it at the measurement's stamp (the estimated base pose and the
arm's joints), is the model's error at this pose: a tilt error of the estimate, the arm's
kinematic errors. Both grow with reach (0.05 deg of tilt is 2-3 mm at a 3.4 m ceiling, where
the mount's clips engage within 2 mm). The planner commands its end-effector target shifted
by minus this error and judges the phases on the model's position plus the error.

The error is the mean of the recent residuals within `gate` of their median (a reflection
is 5 cm off); the applied shift follows it at most `max_rate`, so a new fix, a blockage or
the first lock never steps the target. No fix for `window`: the shift returns to zero.
A fix taken while the estimate's tilt was still uncertain (its standard deviation beyond
`max_tilt_std`: the estimator's start-up, 0.1 deg off at 1 s and settled after about 3 s)
is not kept: the mean would carry that transient for a whole window after it has gone
(2.5 mm at a grasp 3.6 s into a closed-loop run against 0.1 mm settled).

A panel is picked where the suction frame really was: what of the error the shift had not
yet taken out at the grasp displaced the panel on the cup (2 mm in a closed-loop ceiling
run, the mount's clips engage within 2 mm). `grasped` keeps that displacement in ee_link and
the shift carries it to the mark, until `released`.
ROS-free: stamps [s] on the planner's clock, positions [m] in odom.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DockingCorrectionConfig:
    enabled: bool = True
    prism: tuple[float, float, float] = (-0.1, 0.0, 0.2)  # [m] the prism in ee_link (config/sim.yaml's suction_prism)
    window: float = 3.0  # [s] residuals of this long averaged
    min_fixes: int = 10  # [-] fewer in the window: no correction
    gate: float = 0.01  # [m] a residual this far from the window's median is not averaged
    max_correction: float = 0.02  # [m] a larger error is refused (the wrong prism, a bad set-up)
    max_rate: float = 0.002  # [m/s] how fast the applied shift may change
    history: float = 1.0  # [s] the model's prism positions kept (beyond the fixes' latency)
    max_tilt_std: float = 0.035  # [deg] a fix taken while the estimate's roll or pitch is less sure is not kept

    def validate(self) -> DockingCorrectionConfig:
        for key in ("window", "gate", "max_correction", "max_rate", "history", "max_tilt_std"):
            if not getattr(self, key) > 0.0:
                raise ValueError(f"docking_correction.{key} must be positive, got {getattr(self, key)}")
        if self.min_fixes < 1:
            raise ValueError(f"docking_correction.min_fixes must be at least 1, got {self.min_fixes}")
        if len(self.prism) != 3 or not np.all(np.isfinite(self.prism)):
            raise ValueError(f"docking_correction.prism must be 3 finite numbers, got {self.prism}")
        return self


class DockingCorrection:
    def __init__(self, config: DockingCorrectionConfig) -> None:
        self.config = config.validate()
        self.prism = np.array(config.prism, dtype=float)
        self._model: deque[tuple[float, np.ndarray, bool]] = deque()  # (stamp, prism in odom, tilt settled)
        self._residuals: deque[tuple[float, np.ndarray]] = deque()  # (stamp, measured - model)
        self.error = np.zeros(3)  # [m] the model's error now estimated (zero: none)
        self.applied = np.zeros(3)  # [m] the shift applied (rate-limited)
        self.on_cup = np.zeros(3)  # [m] in ee_link: the held panel's displacement on the cup from the model's
        self.refused = False  # the error was beyond max_correction at the last update

    @property
    def fixes(self) -> int:
        """The residuals in the window at the last update."""
        return len(self._residuals)

    @property
    def tilt_settled(self) -> bool:
        """Whether the estimate's tilt was within `max_tilt_std` at the newest model pose."""
        return bool(self._model) and self._model[-1][2]

    def record_model(
        self, stamp: float, ee_position: np.ndarray, ee_rotation: np.ndarray, tilt_std: float = 0.0
    ) -> None:
        """The model's ee_link pose in odom at `stamp` (from the estimated base and the
        joints), and the estimate's roll / pitch standard deviation then [rad]; the prism's
        position is kept for the fixes to come."""
        if self._model and stamp <= self._model[-1][0]:
            return
        prism = np.asarray(ee_position, dtype=float) + np.asarray(ee_rotation) @ self.prism
        self._model.append((stamp, prism, bool(tilt_std <= np.radians(self.config.max_tilt_std))))
        while self._model and self._model[0][0] < stamp - self.config.history:
            self._model.popleft()

    def model_at(self, stamp: float) -> np.ndarray | None:
        """The model's prism position at `stamp`, interpolated; None outside the history or
        where the estimate's tilt had not settled."""
        if not self._model or not self._model[0][0] <= stamp <= self._model[-1][0]:
            return None
        stamps = np.array([s for s, _, _ in self._model])
        k = int(np.searchsorted(stamps, stamp))
        if stamps[k] == stamp:
            _, p, settled = self._model[k]
            return p.copy() if settled else None
        (t0, p0, settled0), (t1, p1, settled1) = self._model[k - 1], self._model[k]
        if not (settled0 and settled1):
            return None
        return p0 + (stamp - t0) / (t1 - t0) * (p1 - p0)

    def on_fix(self, stamp: float, measured: np.ndarray) -> bool:
        """The suction prism measured in odom at `stamp`; whether it was kept (the model had a
        position then, on a settled tilt)."""
        model = self.model_at(stamp)
        if model is None:
            return False
        self._residuals.append((stamp, np.asarray(measured, dtype=float) - model))
        return True

    def grasped(self, ee_rotation: np.ndarray) -> None:
        """The cup took the panel with ee_link at `ee_rotation` (odom <- ee_link, the model's)."""
        self.on_cup = np.asarray(ee_rotation).T @ (self.applied - self.error)

    def released(self) -> None:
        self.on_cup = np.zeros(3)

    def panel_offset(self, ee_rotation: np.ndarray) -> np.ndarray:
        """[m] in odom: add it to the measured ee_link position for where the panel puts it."""
        return np.asarray(ee_rotation) @ self.on_cup

    def update(self, now: float, dt: float, ee_rotation: np.ndarray) -> np.ndarray:
        """The shift to apply now (subtract it from the end-effector target's position, whose
        orientation is `ee_rotation`)."""
        c = self.config
        while self._residuals and self._residuals[0][0] < now - c.window:
            self._residuals.popleft()
        self.error, self.refused = np.zeros(3), False
        if c.enabled and len(self._residuals) >= c.min_fixes:
            residuals = np.array([r for _, r in self._residuals])
            median = np.median(residuals, axis=0)
            kept = residuals[np.linalg.norm(residuals - median, axis=1) <= c.gate]
            if len(kept) >= c.min_fixes:
                error = kept.mean(axis=0)
                self.refused = bool(np.linalg.norm(error) > c.max_correction)
                if not self.refused:
                    self.error = error
        step = self.error + self.panel_offset(ee_rotation) - self.applied
        limit = c.max_rate * max(dt, 0.0)
        size = float(np.linalg.norm(step))
        self.applied = self.applied + (step if size <= limit else step * (limit / size))
        return self.applied.copy()
