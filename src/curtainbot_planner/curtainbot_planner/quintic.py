"""Quintic polynomials: the C2 building block of every planned trajectory.

A quintic is fixed by position, velocity and acceleration at both ends of its interval, so
segments joined with equal boundary states are continuous up to acceleration (C2). All
trajectories of the planner (trunk, swing feet, end-effector) are built from them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Quintic:
    """Vector-valued quintic p(t) = sum_k c_k (t - t0)^k on [t0, t0 + duration]."""

    t0: float  # [s]
    duration: float  # [s]
    coefficients: np.ndarray  # (6, dim)

    @staticmethod
    def from_boundary(
        t0: float,
        duration: float,
        p0: np.ndarray,
        v0: np.ndarray,
        a0: np.ndarray,
        p1: np.ndarray,
        v1: np.ndarray,
        a1: np.ndarray,
    ) -> Quintic:
        """The quintic that starts at (p0, v0, a0) and ends at (p1, v1, a1) after `duration` [s]."""
        if not duration > 0.0:
            raise ValueError(f"quintic duration must be positive, got {duration}")
        p0, v0, a0, p1, v1, a1 = (np.atleast_1d(np.asarray(x, dtype=float)) for x in (p0, v0, a0, p1, v1, a1))
        dt = duration
        c0, c1, c2 = p0, v0, a0 / 2.0
        h = p1 - p0 - v0 * dt - a0 * dt * dt / 2.0
        dv = v1 - v0 - a0 * dt
        da = a1 - a0
        c3 = (10.0 * h - 4.0 * dv * dt + 0.5 * da * dt * dt) / dt**3
        c4 = (-15.0 * h + 7.0 * dv * dt - da * dt * dt) / dt**4
        c5 = (6.0 * h - 3.0 * dv * dt + 0.5 * da * dt * dt) / dt**5
        return Quintic(float(t0), float(dt), np.vstack([c0, c1, c2, c3, c4, c5]))

    @staticmethod
    def rest_to_rest(t0: float, duration: float, p0: np.ndarray, p1: np.ndarray) -> Quintic:
        """Minimum-jerk motion from rest at p0 to rest at p1."""
        zero = np.zeros_like(np.atleast_1d(np.asarray(p0, dtype=float)))
        return Quintic.from_boundary(t0, duration, p0, zero, zero, p1, zero, zero)

    @property
    def t1(self) -> float:
        return self.t0 + self.duration

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at t, clamped to the interval."""
        s = min(max(t - self.t0, 0.0), self.duration)
        s2 = s * s
        s3 = s2 * s
        basis = np.array(
            [
                [1.0, s, s2, s3, s3 * s, s3 * s2],
                [0.0, 1.0, 2.0 * s, 3.0 * s2, 4.0 * s3, 5.0 * s3 * s],
                [0.0, 0.0, 2.0, 6.0 * s, 12.0 * s2, 20.0 * s3],
            ]
        )
        p, v, a = basis @ self.coefficients
        return p, v, a


class PiecewiseQuintic:
    """Consecutive quintics; before the first it holds the first start state, after the last it
    extrapolates the last end state at constant velocity (zero velocity: a hold)."""

    def __init__(self, segments: list[Quintic]) -> None:
        if not segments:
            raise ValueError("a piecewise quintic needs at least one segment")
        self.segments = list(segments)
        self._starts = np.array([s.t0 for s in self.segments])

    @property
    def t0(self) -> float:
        return self.segments[0].t0

    @property
    def t1(self) -> float:
        return self.segments[-1].t1

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if t >= self.t1:
            p, v, _ = self.segments[-1].evaluate(self.t1)
            return p + v * (t - self.t1), v, np.zeros_like(p)
        index = max(int(np.searchsorted(self._starts, t, side="right")) - 1, 0)
        return self.segments[index].evaluate(t)

    def append(self, segment: Quintic) -> None:
        self.segments.append(segment)
        self._starts = np.append(self._starts, segment.t0)
