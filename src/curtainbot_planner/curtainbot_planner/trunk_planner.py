"""Trunk motion of base_link in odom: from a velocity command, to a goal pose, or to a stop.

The trunk trajectory is two piecewise quintics: the planar part (x, y, yaw) that the gait
carries, and the posture (z, roll, pitch) that the arm asks for. Yaw is not wrapped, so
a 360 degree turn is a plain ramp from psi to psi + 2 pi. Every segment starts with the
state the previous one ended with, so position, velocity and acceleration are continuous.

Speed limits follow from the gait: a stance foot moves relative to the trunk by at most
`stride` during one stance, so |v| + |omega| r_foot <= stride / stance_duration, with
r_foot the largest horizontal distance of a nominal foothold from base_link.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from curtainbot_planner.planner_config import GaitConfig
from curtainbot_planner.quintic import PiecewiseQuintic, Quintic
from curtainbot_planner.rotations import euler_rates_to_angular, rotation_from_rpy


@dataclass(frozen=True)
class TrunkState:
    """base_link in odom; velocities and accelerations expressed in odom."""

    position: np.ndarray  # [m]
    rpy: np.ndarray  # [rad] roll, pitch, yaw (yaw unwrapped)
    velocity: np.ndarray  # [m/s]
    angular_velocity: np.ndarray  # [rad/s]
    acceleration: np.ndarray  # [m/s^2]
    angular_acceleration: np.ndarray  # [rad/s^2]
    planar_rates: np.ndarray  # (3, 3): rows p, v, a of (x, y, yaw)
    posture_rates: np.ndarray  # (3, 3): rows p, v, a of (z, roll, pitch)

    @property
    def rotation(self) -> np.ndarray:
        return rotation_from_rpy(*self.rpy)

    @property
    def yaw(self) -> float:
        return float(self.rpy[2])

    @staticmethod
    def at_rest(x: float, y: float, yaw: float, z: float, roll: float = 0.0, pitch: float = 0.0) -> TrunkState:
        zero = np.zeros(3)
        return TrunkState(
            np.array([x, y, z]),
            np.array([roll, pitch, yaw]),
            zero,
            zero,
            zero,
            zero,
            np.vstack([[x, y, yaw], zero, zero]),
            np.vstack([[z, roll, pitch], zero, zero]),
        )


class TrunkTrajectory:
    """Trunk pose, twist and acceleration as a function of time [s]."""

    def __init__(self, planar: PiecewiseQuintic, posture: PiecewiseQuintic) -> None:
        self.planar = planar
        self.posture = posture

    @property
    def t0(self) -> float:
        return min(self.planar.t0, self.posture.t0)

    @property
    def t1(self) -> float:
        """End of motion: after it the trunk holds (all end states are at rest)."""
        return max(self.planar.t1, self.posture.t1)

    def evaluate(self, t: float) -> TrunkState:
        (x, y, yaw), (vx, vy, wz), (ax, ay, az_yaw) = self.planar.evaluate(t)
        (z, roll, pitch), (vz, droll, dpitch), (az, ddroll, ddpitch) = self.posture.evaluate(t)
        rpy = np.array([roll, pitch, yaw])
        omega, alpha = euler_rates_to_angular(rpy, np.array([droll, dpitch, wz]), np.array([ddroll, ddpitch, az_yaw]))
        return TrunkState(
            np.array([x, y, z]),
            rpy,
            np.array([vx, vy, vz]),
            omega,
            np.array([ax, ay, az]),
            alpha,
            np.vstack([[x, y, yaw], [vx, vy, wz], [ax, ay, az_yaw]]),
            np.vstack([[z, roll, pitch], [vz, droll, dpitch], [az, ddroll, ddpitch]]),
        )


def speed_limits(gait: GaitConfig, foot_radius_max: float) -> tuple[float, float]:
    """Largest trunk speed [m/s] and yaw rate [rad/s] (each alone) the gait's stride allows."""
    stance = gait.duty_factor * gait.cycle_time
    linear = gait.stride / stance
    return linear, linear / foot_radius_max


def _ramp(t0: float, duration: float, p0: np.ndarray, v0: np.ndarray, a0: np.ndarray, v1: np.ndarray) -> Quintic:
    """From (p0, v0, a0) to velocity v1 with zero acceleration after `duration`."""
    p1 = p0 + duration * (v0 + v1) / 2.0 + a0 * duration**2 / 12.0
    return Quintic.from_boundary(t0, duration, p0, v0, a0, p1, v1, np.zeros_like(p0))


def hold_segment(t0: float, rates: np.ndarray, duration: float = 1e-3) -> Quintic:
    """A segment that holds the position `rates[0]` (at rest)."""
    zero = np.zeros_like(rates[0])
    return Quintic.from_boundary(t0, duration, rates[0], zero, zero, rates[0], zero, zero)


def plan_rest_to_rest_profile(t0: float, speed_max: float, ramp_time: float) -> PiecewiseQuintic:
    """Scalar s(t) from 0 to 1, at rest at both ends, |ds/dt| <= speed_max [1/s].

    Ramp up over `ramp_time`, cruise, ramp down; a single minimum-jerk segment (peak
    speed 1.875 / T, peak acceleration 5.77 / T^2) when the distance is too short to
    cruise, no shorter than keeps its acceleration within the ramps' (1.875 speed_max /
    ramp_time): a small move by the speed limit alone took 0.1 s (a 0.45 deg turn at
    4 rad/s^2).
    """
    if speed_max * ramp_time >= 1.0:
        by_speed = 1.875 / speed_max
        by_acceleration = math.sqrt(10.0 / math.sqrt(3.0) * ramp_time / (1.875 * speed_max))
        return PiecewiseQuintic([Quintic.rest_to_rest(t0, max(by_speed, by_acceleration, 1e-3), [0.0], [1.0])])
    zero = np.zeros(1)
    up = _ramp(t0, ramp_time, zero, zero, zero, np.array([speed_max]))
    s_up = float(up.evaluate(up.t1)[0][0])
    cruise_time = (1.0 - 2.0 * s_up) / speed_max
    cruise = Quintic.from_boundary(up.t1, cruise_time, [s_up], [speed_max], zero, [1.0 - s_up], [speed_max], zero)
    down = Quintic.from_boundary(cruise.t1, ramp_time, [1.0 - s_up], [speed_max], zero, [1.0], zero, zero)
    return PiecewiseQuintic([up, cruise, down])


class _ScaledProfile(PiecewiseQuintic):
    """p(t) = start + s(t) * delta for a scalar profile s."""

    def __init__(self, profile: PiecewiseQuintic, start: np.ndarray, delta: np.ndarray) -> None:
        segments = []
        for segment in profile.segments:
            c = segment.coefficients  # (6, 1)
            coefficients = c * delta[None, :]
            coefficients[0] += start
            segments.append(Quintic(segment.t0, segment.duration, coefficients))
        super().__init__(segments)


def plan_trunk_to_pose(
    start: TrunkState,
    t0: float,
    goal_xy: np.ndarray,
    goal_yaw: float,
    gait: GaitConfig,
    foot_radius_max: float,
    ramp_time: float,
    posture: np.ndarray | None = None,
    posture_time: float = 1.0,
) -> TrunkTrajectory:
    """Straight line from a trunk at rest to (goal_xy, goal_yaw) [m, rad], yaw unwrapped to
    the nearest equivalent of goal_yaw unless the caller already unwrapped it."""
    v_max, w_max = speed_limits(gait, foot_radius_max)
    start_planar = start.planar_rates[0]
    delta = np.array([goal_xy[0] - start_planar[0], goal_xy[1] - start_planar[1], goal_yaw - start_planar[2]])
    distance, turn = math.hypot(delta[0], delta[1]), abs(delta[2])
    # |v| + |w| r <= v_max along the whole path: speed of s below 1 / (d / v_max + turn / w_max).
    need = distance / v_max + turn / w_max
    if need < 1e-9:
        planar = PiecewiseQuintic([hold_segment(t0, start.planar_rates)])
    else:
        planar = _ScaledProfile(plan_rest_to_rest_profile(t0, 1.0 / need, ramp_time), start_planar, delta)
    return TrunkTrajectory(planar, plan_posture(start, t0, posture, posture_time))


def plan_posture(start: TrunkState, t0: float, posture: np.ndarray | None, duration: float) -> PiecewiseQuintic:
    """From the start posture (z, roll, pitch) to `posture` at rest (or hold it)."""
    if posture is None or (
        np.allclose(posture, start.posture_rates[0], atol=1e-9) and not start.posture_rates[1:].any()
    ):
        return PiecewiseQuintic([hold_segment(t0, start.posture_rates)])
    zero = np.zeros(3)
    rates = start.posture_rates
    return PiecewiseQuintic([Quintic.from_boundary(t0, duration, rates[0], rates[1], rates[2], posture, zero, zero)])


def plan_trunk_velocity(
    start: TrunkState,
    t0: float,
    velocity: np.ndarray,
    cruise_time: float,
    ramp_time: float,
    posture: np.ndarray | None = None,
    posture_time: float = 1.0,
) -> TrunkTrajectory:
    """Ramp from the start state to the planar velocity (vx, vy, wz) [m/s, rad/s, odom],
    hold it for `cruise_time` [s], then ramp down to rest."""
    velocity = np.asarray(velocity, dtype=float)
    rates = start.planar_rates
    up = _ramp(t0, ramp_time, rates[0], rates[1], rates[2], velocity)
    p_up = up.evaluate(up.t1)[0]
    zero = np.zeros(3)
    segments = [up]
    if cruise_time > 0.0:
        cruise = Quintic.from_boundary(
            up.t1, cruise_time, p_up, velocity, zero, p_up + velocity * cruise_time, velocity, zero
        )
        segments.append(cruise)
    last = segments[-1]
    p_last = last.evaluate(last.t1)[0]
    segments.append(_ramp(last.t1, ramp_time, p_last, velocity, zero, zero))
    return TrunkTrajectory(PiecewiseQuintic(segments), plan_posture(start, t0, posture, posture_time))


def plan_trunk_stop(start: TrunkState, t0: float, stop_time: float) -> TrunkTrajectory:
    """Decelerate smoothly from any state to rest in `stop_time` [s] (cancel, stale state)."""
    planar, posture = start.planar_rates, start.posture_rates
    zero = np.zeros(3)
    return TrunkTrajectory(
        PiecewiseQuintic([_ramp(t0, stop_time, planar[0], planar[1], planar[2], zero)]),
        PiecewiseQuintic([_ramp(t0, stop_time, posture[0], posture[1], posture[2], zero)]),
    )
