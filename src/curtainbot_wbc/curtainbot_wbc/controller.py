"""The whole-body controller: state and targets in, joint command out, once per cycle.

Decision variables x = [vdot (30), f / f0 (3 per stance foot)]: the forces are scaled by
f0 (the robot's weight over six feet) so that every variable is of order one for the
solver and its regularization. Joint torques follow from the actuated rows of the
dynamics, tau = S (M vdot + h - Jc' f), so they are bounded in level 1 without being
variables. Level 1 (physical consistency): the floating-base rows of the dynamics,
stance feet's ground contacts not accelerating (the spheres roll; the forces act there),
normal-force bounds, friction pyramids, torque bounds from the cylinders' force limits
through the state-dependent moment arms, and joint position and velocity (cylinder flow)
limits as acceleration bounds. The task levels follow
config/wbc.yaml. Matrices are preallocated per contact set and filled in place.
A failed or non-finite solve never reaches the output: `step` holds the last good
command and reports why.
"""

from __future__ import annotations

import contextlib
import enum
import math
import time
from dataclasses import dataclass, field

import numba
import numpy as np

from curtainbot_model.config import RobotConfig
from curtainbot_model.cylinder_set import CylinderSet
from curtainbot_model.model_report import standing_base_height, standing_leg_configuration
from curtainbot_model.support_polygon import support_margin
from curtainbot_wbc.config import WbcConfig
from curtainbot_wbc.desired_state import integrate_desired, project_stance_legs
from curtainbot_wbc.dynamics import RobotState, WholeBodyDynamics
from curtainbot_wbc.exceptions import ImplausibleInputError, InvalidInputError, SolverError
from curtainbot_wbc.hierarchical_qp import HierarchicalQp, LevelResult, PhysicalConstraints, StackedLevels, TaskLevel
from curtainbot_wbc.physical_rows import actuated_torques, all_finite, fill_acceleration_bounds, fill_physical_rows
from curtainbot_wbc.plausibility import Rejection, exceeds, height_violation, motion_violation
from curtainbot_wbc.qp_backends import INFINITY, make_backend
from curtainbot_wbc.tasks import (
    FootTarget,
    FrameTarget,
    TaskError,
    fill_foot_task,
    fill_frame_task,
    fill_posture_task,
)


@numba.njit(cache=True)
def orthonormality_error(rotation: np.ndarray) -> float:
    """max |R R' - I| of a 3 x 3 matrix: numpy's matrix product and reductions cost 8 us
    per matrix, Python floats 2 us, this kernel under 1 us."""
    error = 0.0
    for r in range(3):
        for c in range(r, 3):
            dot = rotation[r, 0] * rotation[c, 0] + rotation[r, 1] * rotation[c, 1] + rotation[r, 2] * rotation[c, 2]
            error = max(error, abs(dot - 1.0) if r == c else abs(dot))
    return error


def _orthonormality_error(rotation: np.ndarray) -> float:
    """orthonormality_error of anything array-like, inf when it is not 3 x 3."""
    try:
        matrix = np.ascontiguousarray(rotation, dtype=float)
    except (TypeError, ValueError):
        return math.inf
    return orthonormality_error(matrix) if matrix.shape == (3, 3) else math.inf


@numba.njit(cache=True)
def mean_height(points: np.ndarray) -> float:
    """Mean z of the rows of an (n, 3) array (numpy's slice and mean cost ~4 us)."""
    total = 0.0
    for i in range(points.shape[0]):
        total += points[i, 2]
    return total / max(points.shape[0], 1)


class CommandMode(enum.IntEnum):
    """What a cycle's command is (WbcStatus.mode)."""

    CONTROLLING = 0  # the QP's solution for the targets
    HOLDING = 1  # an input missing, stale, invalid or implausible: the last safe posture
    FALLBACK = 2  # the solve failed: the last good command


@dataclass
class WbcTargets:
    """The planner's targets for one cycle (all in odom)."""

    trunk: FrameTarget
    end_effector: FrameTarget
    feet: list[FootTarget]  # six, leg1 .. leg6
    payload_mass: float = 0.0  # [kg] on ee_link


@dataclass
class WbcCommand:
    """One cycle's output, joints in the robot config's canonical order."""

    joint_positions: np.ndarray  # [rad] integrated desired positions for the position loops
    joint_velocities: np.ndarray  # [rad/s] integrated desired velocities
    joint_accelerations: np.ndarray  # [rad/s^2]
    joint_torques: np.ndarray  # [N m]
    base_acceleration: np.ndarray  # base_link [m/s^2, rad/s^2], in base_link (Pinocchio's convention)
    contact_forces: dict[int, np.ndarray]  # stance leg index (0..5) -> ground force on the foot [N], odom
    levels: list[LevelResult] = field(default_factory=list)
    task_errors: list[TaskError] = field(default_factory=list)
    support_margin: float = 0.0  # [m]
    cycle_time: float = 0.0  # [s]
    fallback_reason: str = ""  # non-empty when this is the last good command held
    mode: CommandMode = CommandMode.CONTROLLING
    rejection: Rejection | None = None  # the plausibility limit an input broke (HOLDING)

    @property
    def fallback_active(self) -> bool:
        return bool(self.fallback_reason)


class _Layout:
    """Preallocated level-1 and task matrices for one set of stance feet."""

    def __init__(self, controller: WholeBodyController, stance: tuple[int, ...]) -> None:
        dyn, cfg = controller.dynamics, controller.config
        nv, nc, joints = dyn.nv, len(stance), len(dyn.v_index)
        self.stance = stance
        self.swing = tuple(i for i in range(len(controller.robot.legs)) if i not in stance)
        self.n = n = nv + 3 * nc
        self.stance_legs = np.array(stance, dtype=np.int64)
        self.contact_jacobian = np.zeros((3 * nc, nv))
        self.contact_drift = np.zeros(3 * nc)
        self.foot_positions = np.zeros((nc, 3))  # stance feet's sphere centres [m], odom
        # Each stance leg's joints (canonical order) and their columns in the Jacobians.
        names = controller.robot.joint_names
        self.stance_joints = np.array(
            [[names.index(name) for name in controller.robot.legs[leg].joint_names] for leg in stance], dtype=np.int64
        ).reshape(nc, 3)
        self.stance_columns = np.ascontiguousarray(dyn.v_index[self.stance_joints])
        # Equality rows: stance feet (3 per foot), then the floating-base dynamics (6). In
        # that order the Householder QR of level 1 skips the contact rows' zero force columns.
        self.equalities = np.zeros((6 + 3 * nc, n))
        self.equality_targets = np.zeros(6 + 3 * nc)
        # Inequality rows: friction (4 per foot), torques, joint accelerations, normal forces.
        self.torque_rows = slice(4 * nc, 4 * nc + joints)
        self.joint_rows = slice(self.torque_rows.stop, self.torque_rows.stop + joints)
        normal_rows = slice(self.joint_rows.stop, self.joint_rows.stop + nc)
        self.inequalities = np.zeros((normal_rows.stop, n))
        self.lower = np.full(normal_rows.stop, -INFINITY)
        self.upper = np.full(normal_rows.stop, INFINITY)
        mu = controller.friction
        for k in range(nc):
            fz = nv + 3 * k + 2
            for axis in range(2):  # -mu' fz <= f_t <= mu' fz, as two one-sided rows
                row = 4 * k + 2 * axis
                self.inequalities[row, nv + 3 * k + axis], self.inequalities[row, fz] = 1.0, -mu
                self.upper[row] = 0.0
                self.inequalities[row + 1, nv + 3 * k + axis], self.inequalities[row + 1, fz] = 1.0, mu
                self.lower[row + 1] = 0.0
        self.inequalities[self.joint_rows.start + np.arange(joints), dyn.v_index] = 1.0
        self.inequalities[normal_rows.start + np.arange(nc), nv + 2 + 3 * np.arange(nc)] = 1.0
        self.lower[normal_rows] = cfg.normal_force_min / controller.force_scale
        self.upper[normal_rows] = cfg.normal_force_max / controller.force_scale
        self.constraints = PhysicalConstraints(
            self.equalities, self.equality_targets, self.inequalities, self.lower, self.upper
        )
        # Task levels, each task a block of rows.
        sizes = {
            "end_effector": 6,
            "trunk": 6,
            "swing_feet": 3 * len(self.swing),
            "posture": joints,
            "torque": joints,
            "contact_forces": 3 * nc,
        }
        levels: list[TaskLevel] = []
        for priority, names in enumerate(cfg.levels, start=2):
            present = tuple(name for name in names if sizes[name] > 0)
            if present:
                rows = sum(sizes[name] for name in present)
                levels.append(TaskLevel(priority, present, np.zeros((rows, n)), np.zeros(rows)))
        self.stacked = StackedLevels.of(levels)
        self.levels = self.stacked.levels
        self.blocks: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        for level in self.levels:
            start = 0
            for name in level.tasks:
                stop = start + sizes[name]
                self.blocks[name] = (level.matrix[start:stop], level.vector[start:stop])
                start = stop
        # Each swing foot's 3 task rows, as views made once.
        self.swing_rows: tuple[tuple[np.ndarray, np.ndarray], ...] = ()
        if self.swing:
            matrix, vector = self.blocks["swing_feet"]
            self.swing_rows = tuple(
                (matrix[3 * k : 3 * k + 3], vector[3 * k : 3 * k + 3]) for k in range(len(self.swing))
            )
        posture_matrix, _ = self.blocks["posture"]
        posture_matrix[np.arange(joints), dyn.v_index] = math.sqrt(cfg.tasks["posture"].weight)
        # Contact forces towards zero; x holds f / f0, so the weight [1/N^2] scales by f0^2.
        force_matrix, _ = self.blocks["contact_forces"]
        force_matrix[:, nv:] = math.sqrt(cfg.tasks["contact_forces"].weight) * controller.force_scale * np.eye(3 * nc)


class WholeBodyController:
    def __init__(self, robot: RobotConfig, config: WbcConfig, posture_reference: np.ndarray | None = None) -> None:
        self.robot = robot
        self.config = config
        self.dynamics = WholeBodyDynamics(robot)
        self.cylinders = CylinderSet(robot)
        self.solver = HierarchicalQp(make_backend(config.backend), config.regularization)
        self.joint_lower = np.array([j.lower for j in robot.joints])
        self.joint_upper = np.array([j.upper for j in robot.joints])
        middle = 0.5 * (self.joint_lower + self.joint_upper)
        self.posture_reference = middle if posture_reference is None else np.asarray(posture_reference, dtype=float)
        self.friction = config.friction_coefficient / math.sqrt(2.0)  # pyramid inscribed in the cone
        self.force_scale = robot.total_mass() * robot.gravity / len(robot.legs)  # f0 [N]
        self._torque_scale = math.sqrt(config.tasks["torque"].weight)
        self.failed_solves = 0
        self._state_size = 13 + 2 * len(robot.joints)  # the flat inputs' state values, then the targets'
        self._input_size = self._state_size + 2 * 24 + 9 * len(robot.legs)
        self.limits = config.plausibility
        self._motion_bounds = self.limits.motion_bounds()
        self._foot_radius = sum(leg.foot_radius for leg in robot.legs) / len(robot.legs)  # [m]
        self._layouts: dict[tuple[int, ...], _Layout] = {}
        self._last_good: WbcCommand | None = None
        self._desired_q: np.ndarray | None = None
        self._desired_v: np.ndarray | None = None
        count = len(robot.joints)
        self._zeros = np.zeros(count)  # the stance velocities' reference: contacts at rest
        self._unbounded_low, self._unbounded_high = np.full(count, -np.inf), np.full(count, np.inf)
        self._warm_up()

    def _warm_up(self) -> None:
        """One cycle standing on the nominal footholds, discarded: it compiles or loads from
        numba's cache every kernel (~0.5 s cached, ~10 s compiling) now instead of in the
        first control cycle. The controller's state stays as constructed (no last good
        command, no desired state; the six-feet layout it builds is reused as it is)."""
        standing = standing_leg_configuration(self.robot)
        joints = [
            standing.get(name, reference) for name, reference in zip(self.robot.joint_names, self.posture_reference)
        ]
        state = RobotState.at_rest(standing_base_height(self.robot), joints)
        dyn = self.dynamics
        dyn.update(*dyn.configuration(state))
        feet = [
            FootTarget(True, dyn.frame_placement(f).translation.copy(), np.zeros(3), np.zeros(3))
            for f in dyn.foot_frames
        ]
        trunk, ee = (FrameTarget.at_rest(dyn.frame_placement(f)) for f in (dyn.base_frame, dyn.ee_frame))
        # A configuration this pose does not suit: what is left compiles in the first cycle.
        with contextlib.suppress(SolverError, InvalidInputError):
            self.compute(state, WbcTargets(trunk, ee, feet))
        self._desired_q = self._desired_v = None

    # Inputs ---------------------------------------------------------------------------
    def validate(self, state: RobotState, targets: WbcTargets) -> None:
        """Raise InvalidInputError on non-finite, wrongly sized or out-of-range inputs."""
        feet = targets.feet
        if len(feet) != len(self.robot.legs):
            raise InvalidInputError(f"targets.feet: expected {len(self.robot.legs)} feet, got {len(feet)}")
        trunk, ee = targets.trunk, targets.end_effector
        try:
            flat = np.concatenate(
                (
                    state.base_position,
                    state.base_orientation,
                    state.base_linear_velocity,
                    state.base_angular_velocity,
                    state.joint_positions,
                    state.joint_velocities,
                    trunk.position,
                    trunk.linear_velocity,
                    trunk.angular_velocity,
                    trunk.linear_acceleration,
                    trunk.angular_acceleration,
                    trunk.rotation.ravel(),
                    ee.position,
                    ee.linear_velocity,
                    ee.angular_velocity,
                    ee.linear_acceleration,
                    ee.angular_acceleration,
                    ee.rotation.ravel(),
                    *[f.position for f in feet],
                    *[f.velocity for f in feet],
                    *[f.acceleration for f in feet],
                )
            )
        except (ValueError, AttributeError) as error:
            raise InvalidInputError(f"state or targets: malformed arrays ({error})") from error
        joints = len(self.robot.joints)
        if flat.size != self._input_size or state.joint_positions.size != joints or state.base_orientation.size != 4:
            raise InvalidInputError(
                f"state or targets: expected {joints} joints, 3-vectors, a quaternion and 3 x 3 rotations "
                f"({self._input_size} values), got {flat.size} values"
            )
        if not all_finite(flat[: self._state_size], flat[self._state_size :]):
            raise InvalidInputError("state or targets: non-finite values")
        rejection = motion_violation(flat[self._state_size :], self._motion_bounds)
        if rejection is not None:
            raise ImplausibleInputError(rejection)
        x, y, z, w = np.asarray(state.base_orientation, dtype=float).tolist()
        if abs(math.sqrt(x * x + y * y + z * z + w * w) - 1.0) > 1e-3:
            raise InvalidInputError("state.base_orientation: not a unit quaternion")
        for name, rotation in (("trunk", trunk.rotation), ("end_effector", ee.rotation)):
            if _orthonormality_error(rotation) > 1e-6:
                raise InvalidInputError(f"targets.{name}: rotation is not orthonormal")
        if sum(f.in_contact for f in feet) < 3:
            raise InvalidInputError("targets.feet: fewer than three stance feet")
        if not 0.0 <= targets.payload_mass <= self.robot.payload_max_mass:
            raise InvalidInputError(
                f"targets.payload_mass: {targets.payload_mass} kg outside [0, {self.robot.payload_max_mass}] kg"
            )

    def _layout(self, stance: tuple[int, ...]) -> _Layout:
        layout = self._layouts.get(stance)
        if layout is None:
            layout = self._layouts[stance] = _Layout(self, stance)
        return layout

    # The cycle ------------------------------------------------------------------------
    def compute(self, state: RobotState, targets: WbcTargets) -> WbcCommand:
        """Solve one cycle; raises InvalidInputError or SolverError (see `step`)."""
        started = time.perf_counter()
        self.validate(state, targets)
        dyn, cfg = self.dynamics, self.config
        dyn.set_payload(targets.payload_mass)
        q, v = dyn.configuration(state)
        dyn.update(q, v)
        layout = self._layout(tuple([i for i, foot in enumerate(targets.feet) if foot.in_contact]))
        nv, actuated, f0 = dyn.nv, dyn.v_index, self.force_scale
        joint_q, joint_v = q[dyn.q_index], v[actuated]
        jc, drift, feet = layout.contact_jacobian, layout.contact_drift, layout.foot_positions
        dyn.contact_rows(layout.stance_legs, jc, drift, feet)
        ground = mean_height(feet) - self._foot_radius  # feet holds the stance spheres' centres
        height = height_violation(self.limits, float(targets.trunk.position[2]) - ground)
        if height is not None:
            raise ImplausibleInputError(height)
        mass, nle = dyn.mass_matrix, dyn.nonlinear_effects
        tau_low, tau_high, speed = self.cylinders.joint_limits(joint_q)
        torque_matrix, torque_vector = layout.blocks["torque"]
        fill_physical_rows(
            mass, nle, jc, drift, v, actuated, f0, cfg.contact_damping, tau_low, tau_high,
            layout.equalities, layout.equality_targets, layout.inequalities, layout.lower, layout.upper,
            layout.torque_rows.start, torque_matrix, torque_vector, self._torque_scale,
        )  # fmt: skip
        fill_acceleration_bounds(
            joint_q, joint_v, speed, self.joint_lower, self.joint_upper, cfg.limit_horizon,
            layout.lower, layout.upper, layout.joint_rows.start,
        )  # fmt: skip

        blocks, tasks = layout.blocks, cfg.tasks
        errors = [
            fill_frame_task(
                *blocks["end_effector"], dyn.frame(dyn.ee_frame), v, targets.end_effector, tasks["end_effector"],
                "end_effector",
            ),
            fill_frame_task(*blocks["trunk"], dyn.frame(dyn.base_frame), v, targets.trunk, tasks["trunk"], "trunk"),
        ]  # fmt: skip
        self._check_distances(errors[0], errors[1])
        swing_error, limit = 0.0, self.limits.swing_foot_position
        for leg, (matrix, vector) in zip(layout.swing, layout.swing_rows):
            foot = dyn.frame(dyn.foot_frames[leg])
            error = fill_foot_task(matrix, vector, foot, v, targets.feet[leg], tasks["swing_feet"])
            if error > limit:
                raise ImplausibleInputError(
                    exceeds(f"swing_foot_targets[{self.robot.legs[leg].name}]", "swing_foot_position", error, limit)
                )
            swing_error = max(swing_error, error)
        errors.append(TaskError("swing_feet", swing_error, 0.0))
        errors.append(
            fill_posture_task(blocks["posture"][1], self.posture_reference, joint_q, joint_v, tasks["posture"])
        )

        x, levels = self.solver.solve(layout.constraints, layout.stacked)
        vdot, forces = x[:nv], f0 * x[nv:]
        torques = actuated_torques(mass, nle, jc, actuated, vdot, forces)
        if not all_finite(x, torques):
            raise SolverError("non-finite solution", levels[-1].priority, "non-finite")
        joint_vdot = vdot[actuated]
        desired_q, desired_v = self._integrate(layout, joint_q, joint_v, joint_vdot)
        return WbcCommand(
            joint_positions=desired_q,
            joint_velocities=desired_v,
            joint_accelerations=joint_vdot,
            joint_torques=torques,
            base_acceleration=vdot[:6],
            contact_forces=dict(zip(layout.stance, forces.reshape(-1, 3))),  # rows: views of forces
            levels=levels,
            task_errors=errors,
            support_margin=support_margin(dyn.center_of_mass(), feet),
            cycle_time=time.perf_counter() - started,
        )

    def _check_distances(self, end_effector: TaskError, trunk: TaskError) -> None:
        """Targets too far from their measured frames (the tasks' errors) are rejected."""
        limits = self.limits
        for rejection in (
            exceeds("end_effector_target", "end_effector_position", end_effector.linear, limits.end_effector_position),
            exceeds(
                "end_effector_target", "end_effector_orientation", end_effector.angular, limits.end_effector_orientation
            ),
            exceeds("trunk_target", "trunk_position", trunk.linear, limits.trunk_position),
            exceeds("trunk_target", "trunk_orientation", trunk.angular, limits.trunk_orientation),
        ):
            if rejection is not None:
                raise ImplausibleInputError(rejection)

    def _integrate(
        self, layout: _Layout, joint_q: np.ndarray, joint_v: np.ndarray, joint_vdot: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Desired joint state for the hydraulic position loops (see desired_state):
        integrated from the last desired state, leaking towards the measured one, with the
        stance legs' set-points made consistent with one base motion over fixed contacts."""
        if self._desired_q is None or self._desired_v is None:
            self._desired_q, self._desired_v = joint_q.copy(), joint_v.copy()
        desired_q, desired_v, jc = self._desired_q, self._desired_v, layout.contact_jacobian
        integrate_desired(
            desired_q, desired_v, joint_q, joint_v, joint_vdot,
            self.config.period, self.config.integration_leak, self.joint_lower, self.joint_upper,
        )  # fmt: skip
        joints, columns = layout.stance_joints, layout.stance_columns
        # (A leg at a singularity leaves the integrated set-points as they are.)
        project_stance_legs(desired_q, joint_q, jc, joints, columns, self.joint_lower, self.joint_upper)
        project_stance_legs(desired_v, self._zeros, jc, joints, columns, self._unbounded_low, self._unbounded_high)
        return desired_q.copy(), desired_v.copy()

    def seed_desired_state(self, joint_positions: np.ndarray, joint_velocities: np.ndarray) -> None:
        """Continue the desired-state integration from a known desired state [rad, rad/s], as
        if the last cycle had commanded it: re-running the controller from a recorded
        command (curtainbot_bags' regression)."""
        self._desired_q = np.array(joint_positions, dtype=float)
        self._desired_v = np.array(joint_velocities, dtype=float)

    def step(self, state: RobotState, targets: WbcTargets) -> WbcCommand:
        """One cycle that always returns a finite command: the solution, or on bad input or
        a failed solve the last good command (the measured posture if there is none)."""
        try:
            command = self.compute(state, targets)
        except ImplausibleInputError as error:
            return self.hold(state, str(error), rejection=error.rejection)
        except InvalidInputError as error:
            return self.hold(state, str(error))
        except SolverError as error:
            self.failed_solves += 1
            return self.hold(state, str(error), CommandMode.FALLBACK)
        self._last_good = command
        return command

    def hold(
        self,
        state: RobotState | None,
        reason: str,
        mode: CommandMode = CommandMode.HOLDING,
        rejection: Rejection | None = None,
    ) -> WbcCommand:
        """The last good command with zero motion, or the measured posture if none yet."""
        joints = len(self.robot.joints)
        forces: dict[int, np.ndarray] = {}
        torques = np.zeros(joints)
        if self._last_good is not None:
            positions, torques, forces = (
                self._last_good.joint_positions,
                self._last_good.joint_torques,
                self._last_good.contact_forces,
            )
        else:
            measured = None if state is None else np.asarray(state.joint_positions, dtype=float)
            usable = measured is not None and measured.shape == (joints,) and np.isfinite(measured).all()
            positions = measured if usable else self.posture_reference
        zero = np.zeros(joints)
        return WbcCommand(
            joint_positions=np.array(positions, dtype=float),
            joint_velocities=zero,
            joint_accelerations=zero.copy(),
            joint_torques=np.array(torques, dtype=float),
            base_acceleration=np.zeros(6),
            contact_forces=dict(forces),
            fallback_reason=reason,
            mode=mode,
            rejection=rejection,
        )
