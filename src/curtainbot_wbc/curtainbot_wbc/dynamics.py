"""Floating-base dynamics of the robot from Pinocchio, computed once per cycle.

One `update(q, v)` runs computeAllTerms (mass matrix, nonlinear effects, joint Jacobians,
centre of mass), then the frame kernel (curtainbot_wbc.frame_kinematics) for the frames
the cycle reads: their placements, Jacobians and drifts after that are array reads.
The panel is a variable payload rigidly attached to ee_link.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
import pinocchio as pin

from curtainbot_model.config import RobotConfig
from curtainbot_model.urdf_generator import build_urdf
from curtainbot_wbc.frame_kinematics import FrameKinematics, FrameView


@numba.njit(cache=True)
def rolling_contacts(
    placements: np.ndarray,
    frame_jacobians: np.ndarray,
    drifts: np.ndarray,
    legs: np.ndarray,
    radii: np.ndarray,
    jacobian: np.ndarray,
    drift: np.ndarray,
    centres: np.ndarray,
) -> None:
    """For each leg in `legs` (its foot frame's index in the FrameKinematics arrays), the
    Jacobian and drift of the point at d = -r z (world) from its sphere centre's 6-row
    Jacobian and classical acceleration (linear, angular): the rows of v + w x d and
    a + wdot x d, 3 rows per leg in `jacobian` (3 k x nv) and `drift`; and the centre's
    position in row k of `centres`. A kernel: as numpy row operations the six feet cost
    some 50 us a cycle."""
    for k in range(legs.size):
        leg, row = legs[k], 3 * k
        radius = radii[leg]
        for c in range(frame_jacobians.shape[2]):
            jacobian[row, c] = frame_jacobians[leg, 0, c] - radius * frame_jacobians[leg, 4, c]
            jacobian[row + 1, c] = frame_jacobians[leg, 1, c] + radius * frame_jacobians[leg, 3, c]
            jacobian[row + 2, c] = frame_jacobians[leg, 2, c]
        drift[row] = drifts[leg, 0] - radius * drifts[leg, 4]
        drift[row + 1] = drifts[leg, 1] + radius * drifts[leg, 3]
        drift[row + 2] = drifts[leg, 2]
        for axis in range(3):
            centres[k, axis] = placements[leg, 3, axis]


@numba.njit(cache=True)
def symmetric_from_upper(upper: np.ndarray, out: np.ndarray) -> None:
    """`out` = the symmetric matrix whose upper triangle (diagonal included) is `upper`'s
    (CRBA fills only that one); 8 us as numpy fancy indexing, under 1 us this way."""
    n = upper.shape[0]
    for i in range(n):
        for j in range(i, n):
            out[i, j] = out[j, i] = upper[i, j]


@dataclass
class RobotState:
    """Measured state. Base twist in base_link (as in nav_msgs/Odometry); joints in the
    robot config's canonical order."""

    base_position: np.ndarray  # [m] base_link in odom
    base_orientation: np.ndarray  # unit quaternion (x, y, z, w), base_link in odom
    base_linear_velocity: np.ndarray  # [m/s] in base_link
    base_angular_velocity: np.ndarray  # [rad/s] in base_link
    joint_positions: np.ndarray  # [rad] (24)
    joint_velocities: np.ndarray  # [rad/s] (24)

    @classmethod
    def at_rest(cls, base_height: float, joint_positions: np.ndarray) -> RobotState:
        """Level and still, base_link `base_height` [m] above odom's origin."""
        joints = np.array(joint_positions, dtype=float)
        return cls(
            np.array([0.0, 0.0, base_height]),
            np.array([0.0, 0.0, 0.0, 1.0]),
            np.zeros(3),
            np.zeros(3),
            joints,
            np.zeros(joints.size),
        )


class WholeBodyDynamics:
    """Pinocchio model and data of the robot, with name-based index maps."""

    def __init__(self, robot: RobotConfig) -> None:
        self.robot = robot
        self.model = pin.buildModelFromXML(build_urdf(robot), pin.JointModelFreeFlyer())
        self.data = self.model.createData()
        # Views of the data's arrays, read once: Pinocchio's algorithms write them in place,
        # and each read through its bindings costs 0.5-1.6 us (more within the cycle).
        self._joint_jacobians, self._mass_upper, self._nle = self.data.J, self.data.M, self.data.nle
        self._com = self.data.com[0]
        self.nv = self.model.nv
        self.joint_names = robot.joint_names
        self.q_index = np.array([self.model.joints[self.model.getJointId(n)].idx_q for n in self.joint_names])
        self.v_index = np.array([self.model.joints[self.model.getJointId(n)].idx_v for n in self.joint_names])
        self.foot_frames = tuple(self.model.getFrameId(leg.foot_frame) for leg in robot.legs)
        self.foot_radii = np.array([leg.foot_radius for leg in robot.legs])
        self.base_frame = self.model.getFrameId("base_link")
        self.ee_frame = self.model.getFrameId("ee_link")
        # The feet first: a leg's index is its foot frame's index in the kernel's arrays.
        self.kinematics = FrameKinematics(self.model, (*self.foot_frames, self.base_frame, self.ee_frame))
        self._frame_views = dict(zip((*self.foot_frames, self.base_frame, self.ee_frame), self.kinematics.views))
        ee = self.model.frames[self.ee_frame]
        self._ee_joint = ee.parentJoint
        self._ee_joint_inertia = self.model.inertias[self._ee_joint].copy()
        self._panel_placement = ee.placement * pin.SE3(np.eye(3), np.asarray(robot.payload_com_in_ee))
        self.payload_mass = 0.0
        self.q = pin.neutral(self.model)
        self.v = np.zeros(self.nv)
        self.mass_matrix = np.zeros((self.nv, self.nv))

    def set_payload(self, mass: float) -> None:
        """Carry a panel of `mass` [kg] on ee_link (a 1 m x 1 m x 5 cm plate)."""
        if mass == self.payload_mass:
            return
        inertia = self._ee_joint_inertia
        if mass > 0.0:
            panel = pin.Inertia.FromBox(mass, 0.05, 1.0, 1.0)
            inertia = inertia + self._panel_placement.act(panel)
        self.model.inertias[self._ee_joint] = inertia
        self.payload_mass = mass

    def configuration(self, state: RobotState) -> tuple[np.ndarray, np.ndarray]:
        """Pinocchio (q, v) of a measured state."""
        q = self.q
        q[:3] = state.base_position
        q[3:7] = state.base_orientation
        q[self.q_index] = state.joint_positions
        v = self.v
        v[:3] = state.base_linear_velocity
        v[3:6] = state.base_angular_velocity
        v[self.v_index] = state.joint_velocities
        return q, v

    def update(self, q: np.ndarray, v: np.ndarray) -> None:
        """All the cycle's dynamics terms at (q, v); `self.v` holds v after it (the tasks
        take frame twists as J v)."""
        if v is not self.v:
            self.v[:] = v
        # The frame kernel takes data.J and redoes the forward pass for the drifts (at zero
        # vdot): no forwardKinematics(q, v, 0) pass, and no frame placements in data.oMf.
        pin.computeAllTerms(self.model, self.data, q, v)
        self.kinematics.update(q, v, self._joint_jacobians)
        symmetric_from_upper(self._mass_upper, self.mass_matrix)

    @property
    def nonlinear_effects(self) -> np.ndarray:
        """Coriolis, centrifugal and gravity terms h(q, v) [N, N m]."""
        return self._nle

    def frame(self, frame: int) -> FrameView:
        """Placement, Jacobian and drift of a foot, base_link or ee_link at the last update
        (views the next update rewrites)."""
        return self._frame_views[frame]

    def contact_rows(self, legs: np.ndarray, jacobian: np.ndarray, drift: np.ndarray, centres: np.ndarray) -> None:
        """Jacobian (3 rows per leg, nv columns) and drift of each stance foot's ground contact
        in `legs`, and its sphere centre [m] (a row per leg), written into the arrays: the
        point of the sphere one radius below the centre (flat ground). Holding that point
        still lets the sphere roll as its tibia turns; holding the centre instead slides the
        foot by radius x angle. The drift is the rolling contact's: d/dt (v_centre + w x d)
        with d = -r z fixed in the world, a_centre + wdot x d."""
        kinematics = self.kinematics
        rolling_contacts(
            kinematics.placements, kinematics.jacobians, kinematics.drifts, legs, self.foot_radii,
            jacobian, drift, centres,
        )  # fmt: skip

    def frame_placement(self, frame: int) -> pin.SE3:
        """Any frame's placement at the last update, as Pinocchio's SE3 (for targets and
        tests; the cycle reads `frame`)."""
        return pin.updateFramePlacement(self.model, self.data, frame)

    def center_of_mass(self) -> np.ndarray:
        """Centre of mass [m] in odom (payload included), as computed by update()."""
        return self._com
