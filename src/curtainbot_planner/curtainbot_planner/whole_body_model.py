"""The robot's kinematics and mass distribution for planning, on Pinocchio.

Wraps the model of `curtainbot_model` (the URDF generated from config/robot.yaml, with a
free-flyer base and the panel on ee_link): the arm's forward kinematics and a damped
least-squares inverse kinematics of the six arm joints with the trunk fixed (the arm's
workspace check), the legs' joint angles from the closed-form leg IK (the legs' reach
check), and the whole-body centre of mass with the panel (the stability check).
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from curtainbot_model.config import RobotConfig
from curtainbot_model.leg_kinematics import LegKinematics
from curtainbot_model.model_report import build_model_with_payload
from curtainbot_planner.exceptions import PlannerConfigError
from curtainbot_planner.planner_config import ArmConfig
from curtainbot_planner.rotations import quaternion_from_rotation, rotation_y, rotation_z

MAX_IK_STEP = 0.25  # [rad] largest joint change of one IK iteration


@dataclass(frozen=True)
class ArmIkResult:
    joint_positions: np.ndarray  # [rad] arm_1..manip_3
    position_error: float  # [m] remaining ee_link position error
    orientation_error: float  # [rad] remaining ee_link orientation error
    converged: bool  # both errors within the configured tolerances
    limit_margin: float  # [rad] smallest distance of a joint to its limits


class WholeBodyModel:
    """Kinematics and centre of mass of the whole robot, shared between threads: the
    Pinocchio models are read-only and each thread computes in Data of its own (the planner
    node measures ee_link in its timer while a goal is planned in another thread; one shared
    Data let the timer's forward kinematics overwrite the IK's mid-iteration and reject
    reachable goals as outside the arm's workspace)."""

    def __init__(self, robot: RobotConfig, arm: ArmConfig) -> None:
        self.robot = robot
        self.arm_config = arm
        self.legs = [LegKinematics(spec) for spec in robot.legs]
        self._models: dict[float, pin.Model] = {}
        self._models_lock = threading.Lock()
        self._local = threading.local()  # this thread's (model, Data) per payload
        self.model = self._model(0.0)[0]
        self.arm_joint_names = tuple(n for n in robot.joint_names if not n.startswith("leg"))
        joints = [self.model.joints[self.model.getJointId(n)] for n in self.arm_joint_names]
        self.arm_index_q = np.array([j.idx_q for j in joints])
        self.arm_index_v = np.array([j.idx_v for j in joints])
        self.leg_index_q = np.array(
            [[self.model.joints[self.model.getJointId(n)].idx_q for n in spec.joint_names] for spec in robot.legs]
        )
        self.arm_lower = np.array([robot.joint(n).lower for n in self.arm_joint_names])
        self.arm_upper = np.array([robot.joint(n).upper for n in self.arm_joint_names])
        self.ee_frame = self.model.getFrameId("ee_link")
        self._neutral = pin.neutral(self.model)  # the base at the origin: q of the arm in base_link
        self._check_arm_structure()
        self._wrist_joint = self.model.getJointId("manip_2")
        self._slew_axis = self.model.jointPlacements[self.model.getJointId("arm_1")].translation.copy()
        wrist_0 = self._wrist_in_base(np.zeros(6))
        ee_p0, ee_r0 = self.ee_pose_in_base(np.zeros(6))
        self._wrist_to_ee = ee_r0.T @ (ee_p0 - wrist_0)  # [m] in ee_link; fixed, as manip_3 rolls about it
        self.carry_joint_positions = np.clip(np.asarray(arm.carry_joint_positions), self.arm_lower, self.arm_upper)
        self._seeds, self._seed_keys = self._build_seed_table()

    def _check_arm_structure(self) -> None:
        """The seeds assume the arm of config/robot.yaml: a slew (z), three pitch joints (-y:
        boom, jib, pitch module), a yaw module (z) and a roll module (x); refuse another."""
        expected = ((0, 0, 1), (0, -1, 0), (0, -1, 0), (0, -1, 0), (0, 0, 1), (1, 0, 0))
        axes = tuple(tuple(round(a) for a in self.robot.joint(n).axis) for n in self.arm_joint_names)
        if axes != expected:
            raise PlannerConfigError(
                f"robot arm.chain axes {list(axes)}: the planner's arm IK needs arm_1..manip_3 about "
                f"{list(expected)} (slew, three pitch joints, yaw, roll)"
            )

    def _build_seed_table(self, points: int = 11) -> tuple[np.ndarray, np.ndarray]:
        """Arm configurations over a grid of the three pitch joints (slew, yaw and roll at
        zero), keyed by the wrist point's (radial distance, height) from the slew axis and
        the pitch of the chain there: IK seeds. The wrist point is the yaw module's axis
        (manip_2's origin); everything after it lies along ee_link's x."""
        grids = [np.linspace(lo, hi, points) for lo, hi in zip(self.arm_lower[1:4], self.arm_upper[1:4])]
        mesh = np.array(np.meshgrid(*grids, indexing="ij")).reshape(3, -1).T
        seeds = np.zeros((len(mesh), 6))
        seeds[:, 1:4] = mesh
        keys = []
        for q in seeds:
            wrist = self._wrist_in_base(q)
            keys.append([wrist[0] - self._slew_axis[0], wrist[2], float(np.sum(q[1:4]))])
        return seeds, np.array(keys)

    def _wrist_in_base(self, arm_q: np.ndarray) -> np.ndarray:
        """Origin of the yaw module's joint (manip_2) in base_link [m]."""
        q = self._neutral.copy()
        q[self.arm_index_q] = arm_q
        data = self.data
        pin.forwardKinematics(self.model, data, q)
        return data.oMi[self._wrist_joint].translation.copy()

    def seed_for(self, target_p_in_base: np.ndarray, target_r_in_base: np.ndarray) -> np.ndarray:
        """The seed configuration nearest the target: the slew turned towards the wrist point
        (ee_link's position less the wrist-to-ee offset along the target's axes), the pitch
        joints from the table, yaw and roll from the target's orientation in the slew plane,
        R = Ry(-pitch) Rz(yaw) Rx(roll) (the pitch joints turn about -y)."""
        target_p, target_r = np.asarray(target_p_in_base), np.asarray(target_r_in_base)
        wrist = target_p - target_r @ self._wrist_to_ee
        slew = math.atan2(wrist[1] - self._slew_axis[1], wrist[0] - self._slew_axis[0])
        in_plane = rotation_z(-slew) @ target_r
        x_axis = in_plane[:, 0]
        pitch = math.atan2(x_axis[2], x_axis[0])
        yaw = math.asin(max(-1.0, min(1.0, float(x_axis[1]))))
        rest = rotation_z(-yaw) @ rotation_y(pitch) @ in_plane  # Rx(roll)
        roll = math.atan2(rest[2, 1], rest[1, 1])
        radial = math.hypot(wrist[0] - self._slew_axis[0], wrist[1] - self._slew_axis[1])
        key = np.array([radial, wrist[2], pitch])
        index = int(np.argmin(np.sum(((self._seed_keys - key) * np.array([1.0, 1.0, 0.5])) ** 2, axis=1)))
        seed = self._seeds[index].copy()
        seed[0], seed[4], seed[5] = slew, yaw, roll
        return np.clip(seed, self.arm_lower, self.arm_upper)

    def _model(self, payload_mass: float) -> tuple[pin.Model, pin.Data]:
        """The model with a panel of `payload_mass` [kg] on ee_link and this thread's Data of it."""
        key = round(float(payload_mass), 6)
        mine = self._local.__dict__.setdefault("models", {})
        if key not in mine:
            with self._models_lock:
                if key not in self._models:
                    self._models[key] = build_model_with_payload(self.robot, key)
                model = self._models[key]
            mine[key] = (model, model.createData())
        return mine[key]

    @property
    def data(self) -> pin.Data:
        """This thread's Data of the model without a panel."""
        return self._model(0.0)[1]

    # Arm -------------------------------------------------------------------------------
    def ee_pose_in_base(self, arm_q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """ee_link position [m] and rotation in base_link."""
        q = self._neutral.copy()
        q[self.arm_index_q] = arm_q
        data = self.data
        pin.framesForwardKinematics(self.model, data, q)
        placement = data.oMf[self.ee_frame]
        return placement.translation.copy(), placement.rotation.copy()

    def ee_pose_in_world(
        self, trunk_position: np.ndarray, trunk_rotation: np.ndarray, arm_q: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        p, r = self.ee_pose_in_base(arm_q)
        return trunk_position + trunk_rotation @ p, trunk_rotation @ r

    def solve_arm_ik(
        self,
        trunk_position: np.ndarray,
        trunk_rotation: np.ndarray,
        target_position: np.ndarray,
        target_rotation: np.ndarray,
        initial: np.ndarray | None = None,
        iterations: int | None = None,
        seed_fallback: bool = True,
    ) -> ArmIkResult:
        """Arm joint angles putting ee_link at the target pose in odom, the trunk held fixed.

        Damped least squares on the 6 arm joints, projected onto the joint limits after each
        step, from `initial` or else from the seed table; `converged` says whether the
        remaining errors are within the configured tolerances (a pose that needs a joint
        past its limit is reached only approximately).
        """
        target_p = trunk_rotation.T @ (np.asarray(target_position) - trunk_position)
        target_r = trunk_rotation.T @ np.asarray(target_rotation)
        if initial is not None:
            result = self._solve_arm_ik(target_p, target_r, np.array(initial, dtype=float), iterations)
            if result.converged or not seed_fallback:
                return result
        return self._solve_arm_ik(target_p, target_r, self.seed_for(target_p, target_r), iterations)

    def _solve_arm_ik(
        self, target_p: np.ndarray, target_r: np.ndarray, q_arm: np.ndarray, iterations: int | None
    ) -> ArmIkResult:
        cfg = self.arm_config
        q, data = self._neutral.copy(), self.data
        damping = cfg.ik_damping**2 * np.eye(6)
        position_error = orientation_error = np.inf
        for _ in range(iterations or cfg.ik_iterations):
            q[self.arm_index_q] = q_arm
            pin.forwardKinematics(self.model, data, q)
            placement = pin.updateFramePlacement(self.model, data, self.ee_frame)
            error_p = target_p - placement.translation
            error_r = placement.rotation @ pin.log3(placement.rotation.T @ target_r)
            position_error, orientation_error = float(np.linalg.norm(error_p)), float(np.linalg.norm(error_r))
            if (
                position_error < 0.1 * cfg.ik_position_tolerance
                and orientation_error < 0.1 * cfg.ik_orientation_tolerance
            ):
                break
            jacobian = pin.computeFrameJacobian(self.model, data, q, self.ee_frame, pin.LOCAL_WORLD_ALIGNED)
            j = jacobian[:, self.arm_index_v]
            error = np.concatenate([error_p, error_r])
            # Levenberg-Marquardt damping grows with the error; steps are capped (MAX_IK_STEP).
            step = j.T @ np.linalg.solve(j @ j.T + damping + 0.05 * float(error @ error) * np.eye(6), error)
            largest = float(np.max(np.abs(step)))
            if largest > MAX_IK_STEP:
                step *= MAX_IK_STEP / largest
            q_arm = np.clip(q_arm + step, self.arm_lower, self.arm_upper)
        else:
            p, r = self.ee_pose_in_base(q_arm)
            position_error = float(np.linalg.norm(target_p - p))
            orientation_error = float(np.linalg.norm(pin.log3(r.T @ target_r)))
        margin = float(np.min(np.minimum(q_arm - self.arm_lower, self.arm_upper - q_arm)))
        converged = position_error <= cfg.ik_position_tolerance and orientation_error <= cfg.ik_orientation_tolerance
        return ArmIkResult(q_arm, position_error, orientation_error, converged, margin)

    # Legs ------------------------------------------------------------------------------
    def leg_joint_positions(
        self, trunk_position: np.ndarray, trunk_rotation: np.ndarray, feet_in_world: np.ndarray
    ) -> np.ndarray:
        """(6, 3) joint angles [rad] of the legs for foot-frame positions in odom; raises the
        model's UnreachableError / JointLimitError / SingularConfigurationError."""
        feet_in_base = (np.asarray(feet_in_world) - trunk_position) @ trunk_rotation
        return np.array([leg.inverse_in_base(p) for leg, p in zip(self.legs, feet_in_base)])

    # Whole body ------------------------------------------------------------------------
    def configuration(
        self, trunk_position: np.ndarray, trunk_rotation: np.ndarray, leg_q: np.ndarray, arm_q: np.ndarray
    ) -> np.ndarray:
        q = pin.neutral(self.model)
        q[:3] = trunk_position
        q[3:7] = quaternion_from_rotation(trunk_rotation)
        q[self.leg_index_q.ravel()] = np.asarray(leg_q).ravel()
        q[self.arm_index_q] = arm_q
        return q

    def center_of_mass(
        self,
        trunk_position: np.ndarray,
        trunk_rotation: np.ndarray,
        leg_q: np.ndarray,
        arm_q: np.ndarray,
        payload_mass: float,
    ) -> np.ndarray:
        """Whole-body centre of mass [m] in odom, the panel of `payload_mass` [kg] on ee_link."""
        model, data = self._model(payload_mass)
        return np.array(pin.centerOfMass(model, data, self.configuration(trunk_position, trunk_rotation, leg_q, arm_q)))

    def arm_gravity_torques(self, trunk_rotation: np.ndarray, arm_q: np.ndarray, payload_mass: float) -> np.ndarray:
        """Static torques [N m] of arm_1..manip_3 that hold the arm at `arm_q` on a trunk of
        orientation `trunk_rotation` against gravity, a panel of `payload_mass` [kg] on
        ee_link (Pinocchio's generalized gravity; the legs do not load the arm's joints)."""
        model, data = self._model(payload_mass)
        q = self.configuration(np.zeros(3), trunk_rotation, np.zeros((6, 3)), arm_q)
        return np.array(pin.computeGeneralizedGravity(model, data, q))[self.arm_index_v]

    def ee_motion_in_world(
        self,
        trunk_position: np.ndarray,
        trunk_rotation: np.ndarray,
        trunk_velocity: np.ndarray,
        trunk_angular_velocity: np.ndarray,
        trunk_acceleration: np.ndarray,
        trunk_angular_acceleration: np.ndarray,
        arm_q: np.ndarray,
        arm_v: np.ndarray,
        arm_a: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """ee_link pose, twist and classical acceleration in odom for a moving trunk (all in
        odom) and arm joint positions, velocities and accelerations (Pinocchio kinematics)."""
        q = self.configuration(trunk_position, trunk_rotation, np.zeros((6, 3)), arm_q)
        v = np.zeros(self.model.nv)
        a = np.zeros(self.model.nv)
        v_local, w_local = trunk_rotation.T @ trunk_velocity, trunk_rotation.T @ trunk_angular_velocity
        v[:3], v[3:6] = v_local, w_local
        # the free-flyer's acceleration is the derivative of its body-frame twist
        a[:3] = trunk_rotation.T @ trunk_acceleration - np.cross(w_local, v_local)
        a[3:6] = trunk_rotation.T @ trunk_angular_acceleration
        v[self.arm_index_v], a[self.arm_index_v] = arm_v, arm_a
        data = self.data
        pin.forwardKinematics(self.model, data, q, v, a)
        placement = pin.updateFramePlacement(self.model, data, self.ee_frame)
        twist = pin.getFrameVelocity(self.model, data, self.ee_frame, pin.LOCAL_WORLD_ALIGNED)
        accel = pin.getFrameClassicalAcceleration(self.model, data, self.ee_frame, pin.LOCAL_WORLD_ALIGNED)
        return (
            placement.translation.copy(),
            placement.rotation.copy(),
            twist.linear.copy(),
            twist.angular.copy(),
            accel.linear.copy(),
            accel.angular.copy(),
        )
