"""Plausibility limits on the WBC's inputs: a finite, well-formed target can still be absurd
(0.5 m from where the frame is, 1e3 m/s, a trunk below the feet). Outside a limit the WBC
rejects the input and holds instead of tracking it. Plain data in and out: the controller
checks the targets against the measured frames it computes anyway (the tasks' errors), the
control cycle checks the messages' frames and stamps."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numba
import numpy as np

from curtainbot_wbc.exceptions import WbcConfigError


@dataclass(frozen=True)
class PlausibilityLimits:
    """config/wbc.yaml `plausibility:` (the defaults are the YAML's; the README says why).
    Distances are between a target and its frame as measured this cycle."""

    end_effector_position: float = 0.1  # [m] ee target from the measured ee_link
    end_effector_orientation: float = 0.15  # [rad]
    trunk_position: float = 0.1  # [m] trunk target from the measured base_link
    trunk_orientation: float = 0.15  # [rad]
    swing_foot_position: float = 0.15  # [m] each swing-foot target from the measured foot
    trunk_height_min: float = 0.6  # [m] trunk target above the measured stance feet's ground contacts
    trunk_height_max: float = 1.05  # [m]
    trunk_linear_velocity: float = 0.5  # [m/s]
    trunk_angular_velocity: float = 0.3  # [rad/s]
    trunk_linear_acceleration: float = 0.5  # [m/s^2]
    trunk_angular_acceleration: float = 0.3  # [rad/s^2]
    end_effector_linear_velocity: float = 2.0  # [m/s]
    end_effector_angular_velocity: float = 1.5  # [rad/s]
    end_effector_linear_acceleration: float = 1.5  # [m/s^2]
    end_effector_angular_acceleration: float = 1.0  # [rad/s^2]
    foot_velocity: float = 1.5  # [m/s] every foot's target
    foot_acceleration: float = 3.0  # [m/s^2]
    max_future_stamp: float = 0.05  # [s] how far an input's stamp may be ahead of the WBC's clock
    base_position_sigma: float = 0.05  # [m] base_state's position standard deviation, from its covariance
    frame_id: str = "odom"  # the targets' and base_state's header.frame_id

    def __post_init__(self) -> None:
        for item in fields(self):
            value = getattr(self, item.name)
            if item.name in ("frame_id", "trunk_height_min"):
                continue
            if not (isinstance(value, float) and value > 0.0):  # NaN fails too
                raise WbcConfigError(f"wbc config: plausibility.{item.name} must be a positive number, got {value!r}")
        if not self.frame_id:
            raise WbcConfigError("wbc config: plausibility.frame_id must not be empty")
        if not self.trunk_height_min < self.trunk_height_max:  # NaN fails too
            raise WbcConfigError("wbc config: plausibility.trunk_height_min must be below trunk_height_max")

    @classmethod
    def unlimited(cls) -> PlausibilityLimits:
        """Every limit open (.inf): the solver's own tests, which ask for unreachable targets."""
        bounds = {item.name: math.inf for item in fields(cls) if item.name != "frame_id"}
        return cls(**{**bounds, "trunk_height_min": -math.inf})

    def motion_bounds(self) -> np.ndarray:
        """The bounds of MOTION_LIMITS, in that order (for motion_violation)."""
        return np.array([getattr(self, name) for name, _, _, _ in MOTION_LIMITS])


UNITS = {"position": "m", "orientation": "rad", "velocity": "m/s", "acceleration": "m/s^2", "height": "m"}


@dataclass(frozen=True)
class Rejection:
    """Why an input is implausible: which input, which limit (its config key), the value and
    the allowed range. (input, limit) identifies the episode; the numbers are for people."""

    input: str  # topic, e.g. "end_effector_target"
    limit: str  # key under plausibility: (or "stale_timeout")
    value: float | str
    allowed: str  # e.g. "<= 0.1 m"

    def __str__(self) -> str:
        value = f"{self.value:.4g}" if isinstance(self.value, float) else repr(self.value)
        return f"{self.input} rejected: {self.limit} {value} (allowed {self.allowed})"


def _unit(limit: str) -> str:
    if "angular" in limit:
        return "rad/s^2" if "acceleration" in limit else "rad/s"
    return next(unit for word, unit in UNITS.items() if word in limit)


def exceeds(input_name: str, limit: str, value: float, bound: float) -> Rejection | None:
    """A Rejection when value > bound (an upper limit)."""
    if value <= bound:
        return None
    return Rejection(input_name, limit, float(value), f"<= {bound:g} {_unit(limit)}")


# The target's 3-vectors bounded in norm: (limit, input, offset in the controller's flat
# input array after the state values, count of consecutive 3-vectors). The flat layout is
# WholeBodyController.validate's: trunk (p, v, w, a, alpha, R), end-effector (the same),
# then the six feet's positions, velocities, accelerations.
MOTION_LIMITS = (
    ("trunk_linear_velocity", "trunk_target", 3, 1),
    ("trunk_angular_velocity", "trunk_target", 6, 1),
    ("trunk_linear_acceleration", "trunk_target", 9, 1),
    ("trunk_angular_acceleration", "trunk_target", 12, 1),
    ("end_effector_linear_velocity", "end_effector_target", 27, 1),
    ("end_effector_angular_velocity", "end_effector_target", 30, 1),
    ("end_effector_linear_acceleration", "end_effector_target", 33, 1),
    ("end_effector_angular_acceleration", "end_effector_target", 36, 1),
    ("foot_velocity", "swing_foot_targets", 48 + 18, 6),
    ("foot_acceleration", "swing_foot_targets", 48 + 36, 6),
)
_OFFSETS = np.array([offset for _, _, offset, _ in MOTION_LIMITS], dtype=np.int64)
_COUNTS = np.array([count for _, _, _, count in MOTION_LIMITS], dtype=np.int64)


@numba.njit(cache=True)
def _first_violation(targets: np.ndarray, offsets: np.ndarray, counts: np.ndarray, bounds: np.ndarray):
    """(index into MOTION_LIMITS, norm) of the first 3-vector whose norm exceeds its bound,
    (-1, 0) if none: one kernel call instead of twenty numpy norms (~1 us each)."""
    for k in range(offsets.size):
        for j in range(counts[k]):
            start = offsets[k] + 3 * j
            norm = math.sqrt(targets[start] ** 2 + targets[start + 1] ** 2 + targets[start + 2] ** 2)
            if norm > bounds[k]:
                return k, norm
    return -1, 0.0


def motion_violation(targets: np.ndarray, bounds: np.ndarray) -> Rejection | None:
    """The first target twist or acceleration above its bound; `targets` the target part of
    the controller's flat input array, `bounds` PlausibilityLimits.motion_bounds()."""
    index, norm = _first_violation(targets, _OFFSETS, _COUNTS, bounds)
    if index < 0:
        return None
    limit, input_name, _, _ = MOTION_LIMITS[index]
    return exceeds(input_name, limit, norm, float(bounds[index]))


def estimate_violation(limits: PlausibilityLimits, pose_covariance) -> Rejection | None:
    """A base_state whose position covariance (nav_msgs row-major 6x6) says it is not to be
    trusted: the estimator marks an invalid estimate so (1e6 on the diagonal)."""
    variances = np.array([pose_covariance[0], pose_covariance[7], pose_covariance[14]], dtype=float)
    sigma = math.sqrt(variances.max()) if np.all(variances >= 0.0) else math.nan  # NaN or negative: no covariance
    if sigma <= limits.base_position_sigma:
        return None
    return Rejection("base_state", "base_position_sigma", sigma, f"<= {limits.base_position_sigma:g} m")


def height_violation(limits: PlausibilityLimits, height: float) -> Rejection | None:
    """Trunk target height above the measured stance feet's ground contacts (their mean)
    outside its range."""
    if limits.trunk_height_min <= height <= limits.trunk_height_max:
        return None
    return Rejection(
        "trunk_target", "trunk_height", float(height), f"[{limits.trunk_height_min:g}, {limits.trunk_height_max:g}] m"
    )


def stamp_violation(input_name: str, age: float, stale_timeout: float, max_future_stamp: float) -> Rejection | None:
    """An input's stamp too old (age > stale_timeout) or ahead of the clock (age <
    -max_future_stamp); `age` = now - stamp [s]."""
    if age > stale_timeout:
        return Rejection(input_name, "stale_timeout", float(age), f"stamp age <= {stale_timeout:g} s")
    if age < -max_future_stamp:
        return Rejection(input_name, "max_future_stamp", float(-age), f"stamp ahead by <= {max_future_stamp:g} s")
    return None


def frame_violation(input_name: str, frame_id: str, expected: str) -> Rejection | None:
    if frame_id == expected:
        return None
    return Rejection(input_name, "frame_id", frame_id, repr(expected))
