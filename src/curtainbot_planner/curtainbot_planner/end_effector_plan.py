"""End-effector (ee_link) plans in the world frame: phases of pose segments.

A pose segment moves the position along a quintic and the orientation by a rotation
vector phi(t) applied on the left of the start orientation, R(t) = exp(phi(t)) R0, with
phi a quintic of constant direction (a slerp with a minimum-jerk time law, or a
deceleration about the current rotation axis). Then the world angular velocity is phi'
and the angular acceleration phi'' exactly. The plan is held in odom whatever the trunk
does: the arm compensates the walking. A `CarriedEndEffector` instead rides rigidly on
the trunk (the arm's carry pose while walking or turning without a task).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from curtainbot_planner.quintic import PiecewiseQuintic, Quintic
from curtainbot_planner.rotations import cross, euler_rates_to_angular, rotation_from_rpy
from curtainbot_planner.trunk_planner import TrunkState


@dataclass(frozen=True)
class EndEffectorState:
    position: np.ndarray  # [m] ee_link in odom
    rotation: np.ndarray  # ee_link orientation in odom
    velocity: np.ndarray  # [m/s] odom
    angular_velocity: np.ndarray  # [rad/s] odom
    acceleration: np.ndarray  # [m/s^2] odom
    angular_acceleration: np.ndarray  # [rad/s^2] odom
    suction_on: bool
    payload_mass: float  # [kg]
    phase: str


@dataclass(frozen=True)
class PoseSegment:
    position: Quintic  # 3D
    rotation_vector: Quintic  # 3D, constant direction
    start_rotation: np.ndarray

    @property
    def t0(self) -> float:
        return self.position.t0

    @property
    def t1(self) -> float:
        return self.position.t1

    @staticmethod
    def rest_to_rest(
        t0: float, duration: float, p0: np.ndarray, r0: np.ndarray, p1: np.ndarray, r1: np.ndarray
    ) -> PoseSegment:
        """Minimum-jerk straight line and slerp from pose 0 to pose 1, at rest at both ends."""
        phi = r0 @ pin.log3(r0.T @ r1)  # world-frame rotation vector from r0 to r1
        return PoseSegment(
            Quintic.rest_to_rest(t0, duration, p0, p1), Quintic.rest_to_rest(t0, duration, np.zeros(3), phi), r0
        )

    @staticmethod
    def stop(t0: float, duration: float, state: EndEffectorState) -> PoseSegment:
        """Decelerate from `state` to rest in `duration` [s] (no step in any derivative)."""
        zero = np.zeros(3)

        def ramp(p0: np.ndarray, v0: np.ndarray, a0: np.ndarray) -> Quintic:
            p1 = p0 + duration * v0 / 2.0 + a0 * duration**2 / 12.0
            return Quintic.from_boundary(t0, duration, p0, v0, a0, p1, zero, zero)

        return PoseSegment(
            ramp(state.position, state.velocity, state.acceleration),
            ramp(zero, state.angular_velocity, state.angular_acceleration),
            state.rotation,
        )

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        p, v, a = self.position.evaluate(t)
        phi, omega, alpha = self.rotation_vector.evaluate(t)
        return p, pin.exp3(phi) @ self.start_rotation, v, omega, a, alpha


class ArmMotionSegment:
    """A transfer in the arm's joint space: ee_link follows the forward kinematics of a
    rest-to-rest joint quintic q0 -> q1 on a virtual base that moves rest-to-rest from the
    trunk's planned pose at the segment's start to the one at its end (posture included).

    Straight Cartesian lines between two panel orientations can leave the arm's workspace
    (turning the panel from vertical to face-up needs the arm to unfold); this path is the
    arm's own. It is still a plan in odom, independent of the trunk's actual motion, and at
    rest at both ends, so it joins the Cartesian phases without a step.
    """

    def __init__(self, model, base: PiecewiseQuintic, posture: PiecewiseQuintic, q0, q1, t0: float, duration: float):
        self.model = model
        self.base = base  # (x, y, yaw), rest to rest
        self.posture = posture  # (z, roll, pitch)
        self.joints = Quintic.rest_to_rest(t0, duration, np.asarray(q0, dtype=float), np.asarray(q1, dtype=float))

    @property
    def t0(self) -> float:
        return self.joints.t0

    @property
    def t1(self) -> float:
        return self.joints.t1

    def joint_hint(self, t: float) -> np.ndarray:
        """The arm joints [rad] of this path at t (exact when the trunk is on the virtual base)."""
        return self.joints.evaluate(t)[0]

    def evaluate(self, t: float):
        (x, y, yaw), (vx, vy, wz), (ax, ay, az_yaw) = self.base.evaluate(t)
        (z, roll, pitch), (vz, droll, dpitch), (az, ddroll, ddpitch) = self.posture.evaluate(t)
        rpy = np.array([roll, pitch, yaw])
        omega, alpha = euler_rates_to_angular(rpy, np.array([droll, dpitch, wz]), np.array([ddroll, ddpitch, az_yaw]))
        q, qd, qdd = self.joints.evaluate(t)
        p, r, v, w, a, dw = self.model.ee_motion_in_world(
            np.array([x, y, z]),
            rotation_from_rpy(roll, pitch, yaw),
            np.array([vx, vy, vz]),
            omega,
            np.array([ax, ay, az]),
            alpha,
            q,
            qd,
            qdd,
        )
        return p, r, v, w, a, dw


@dataclass(frozen=True)
class Phase:
    """One phase of an end-effector plan: its segment, suction, payload and acceptance.

    The payload (the WBC's model of the mass on ee_link) is `payload_mass` throughout, or,
    with `payload_mass_end`, ramps from it to that at the phase's end along a minimum-jerk
    law (the transfer of the panel's weight to the mount: no step in the WBC's gravity load).
    """

    name: str
    segment: PoseSegment | ArmMotionSegment
    suction_on: bool
    payload_mass: float  # [kg] at the phase's start
    position_tolerance: float  # [m] at the phase's end
    orientation_tolerance: float  # [rad]
    timeout: float  # [s] from the phase's start
    payload_mass_end: float | None = None  # [kg] at the phase's end (None: constant)

    def payload_at(self, t: float) -> float:
        if self.payload_mass_end is None:
            return self.payload_mass
        span = self.t1 - self.t0
        s = 1.0 if span <= 0.0 else min(max((t - self.t0) / span, 0.0), 1.0)
        blend = s**3 * (10.0 - 15.0 * s + 6.0 * s * s)
        return self.payload_mass + (self.payload_mass_end - self.payload_mass) * blend

    @property
    def t0(self) -> float:
        return self.segment.t0

    @property
    def t1(self) -> float:
        return self.segment.t1

    def end_pose(self) -> tuple[np.ndarray, np.ndarray]:
        p, r, *_ = self.segment.evaluate(self.t1)
        return p, r


class EndEffectorPlan:
    """Consecutive phases; before the first and after the last the ee holds still."""

    def __init__(self, phases: list[Phase]) -> None:
        if not phases:
            raise ValueError("an end-effector plan needs at least one phase")
        self.phases = phases

    @property
    def t0(self) -> float:
        return self.phases[0].t0

    @property
    def t1(self) -> float:
        return self.phases[-1].t1

    def phase_at(self, t: float) -> Phase:
        for phase in self.phases:
            if t < phase.t1:
                return phase
        return self.phases[-1]

    def evaluate(self, t: float, trunk: TrunkState | None = None) -> EndEffectorState:
        phase = self.phase_at(t)
        p, r, v, w, a, alpha = phase.segment.evaluate(t)
        return EndEffectorState(p, r, v, w, a, alpha, phase.suction_on, phase.payload_at(t), phase.name)


class CarriedEndEffector:
    """ee_link fixed in base_link at the arm's carry configuration: follows the trunk."""

    def __init__(self, position_in_base: np.ndarray, rotation_in_base: np.ndarray, payload_mass: float) -> None:
        self.position_in_base = np.asarray(position_in_base, dtype=float)
        self.rotation_in_base = np.asarray(rotation_in_base, dtype=float)
        self.payload_mass = payload_mass
        self.phases: list[Phase] = []

    def evaluate(self, t: float, trunk: TrunkState | None = None) -> EndEffectorState:
        assert trunk is not None, "a carried end-effector needs the trunk state"
        rotation = trunk.rotation
        r = rotation @ self.position_in_base
        w, alpha = trunk.angular_velocity, trunk.angular_acceleration
        return EndEffectorState(
            trunk.position + r,
            rotation @ self.rotation_in_base,
            trunk.velocity + cross(w, r),
            w.copy(),
            trunk.acceleration + cross(alpha, r) + cross(w, cross(w, r)),
            alpha.copy(),
            self.payload_mass > 0.0,
            self.payload_mass,
            "",
        )
