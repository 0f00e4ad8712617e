"""A robotic total station tracking a prism on the chassis, as a construction site's layout
instrument: the prism's position in `map` (the building's frame; in the simulation the world
frame, which is also odom at the scenario's start) at `rate`, each measurement with its noise,
delivered `latency` later with the stamp of when it was taken. The line of sight is blocked
now and then (a worker, a column): no measurement for the episode; once in a while the
instrument locks on a reflection instead of the prism (an outlier `outlier_size` off).

ROS-free: the node calls `sample` on the physics grid and publishes what `take_due` returns.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TotalStationConfig:
    enabled: bool = True
    rate: float = 10.0  # [Hz] measurements (robotic total stations track at 5-20 Hz)
    prism: tuple[float, float, float] = (0.0, 0.0, 0.7)  # [m] the prism in base_link (on the chassis' mast)
    noise: float = 0.002  # [m] 1 sigma per axis (1-3 mm at site distances)
    latency_min: float = 0.05  # [s] from the measurement to its delivery, drawn per measurement
    latency_max: float = 0.15  # [s]
    blocked_rate: float = 0.02  # [1/s] line-of-sight losses
    blocked_duration: float = 1.5  # [s] each
    outlier_probability: float = 0.01  # [-] a measurement of a reflection instead of the prism
    outlier_size: float = 0.05  # [m] how far off such a measurement is
    seed: int = 13

    def validate(self, where: str = "total_station") -> TotalStationConfig:
        positive = ("rate", "noise", "latency_max", "blocked_duration", "outlier_size")
        for key in positive:
            if not getattr(self, key) > 0.0:
                raise ValueError(f"{where}.{key} must be positive, got {getattr(self, key)}")
        if not 0.0 <= self.latency_min <= self.latency_max:
            raise ValueError(f"{where}: need 0 <= latency_min <= latency_max")
        if not (self.blocked_rate >= 0.0 and 0.0 <= self.outlier_probability < 1.0):
            raise ValueError(f"{where}: blocked_rate >= 0 and outlier_probability in [0, 1) expected")
        if not all(np.isfinite(self.prism)):
            raise ValueError(f"{where}.prism must be finite, got {self.prism}")
        return self


@dataclass(frozen=True)
class PrismFix:
    stamp: float  # [s] when it was measured
    position: np.ndarray  # [m] in map
    outlier: bool  # for judging runs only: a consumer cannot know


class TotalStation:
    def __init__(self, config: TotalStationConfig) -> None:
        self.config = config.validate()
        self.rng = np.random.default_rng(config.seed)
        self.prism = np.array(config.prism, dtype=float)
        self.next_measurement: float | None = None
        self.blocked_until = -np.inf
        self.pending: deque[tuple[float, PrismFix]] = deque()  # (delivery time, fix), delivery order
        self.counts = {"measured": 0, "blocked": 0, "outliers": 0}

    def sample(self, time: float, base_position: np.ndarray, base_rotation: np.ndarray, dt: float) -> None:
        """The physics at `time` [s]; `dt` [s] since the previous sample (for the blockages)."""
        c = self.config
        if not c.enabled:
            return
        if self.next_measurement is None:
            self.next_measurement = time
        if c.blocked_rate > 0.0 and time >= self.blocked_until and self.rng.random() < c.blocked_rate * dt:
            self.blocked_until = time + c.blocked_duration
        if time + 1e-9 < self.next_measurement:
            return
        self.next_measurement += 1.0 / c.rate
        if time < self.blocked_until:
            self.counts["blocked"] += 1
            return
        position = np.asarray(base_position, dtype=float) + np.asarray(base_rotation) @ self.prism
        position = position + c.noise * self.rng.standard_normal(3)
        outlier = bool(self.rng.random() < c.outlier_probability)
        if outlier:
            direction = self.rng.standard_normal(3)
            position = position + c.outlier_size * direction / np.linalg.norm(direction)
            self.counts["outliers"] += 1
        self.counts["measured"] += 1
        latency = self.rng.uniform(c.latency_min, c.latency_max)
        self.pending.append((time + latency, PrismFix(time, position, outlier)))

    def take_due(self, now: float) -> list[PrismFix]:
        """The fixes delivered by `now` [s], in delivery order (their stamps may be out of order)."""
        due = sorted((entry for entry in self.pending if entry[0] <= now), key=lambda entry: entry[0])
        if due:
            self.pending = deque(entry for entry in self.pending if entry[0] > now)
        return [fix for _, fix in due]
