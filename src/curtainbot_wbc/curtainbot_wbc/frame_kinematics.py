"""Placements, Jacobians and drifts of the frames the control cycle reads, in one kernel.

Pinocchio's per-frame accessors (oMf[f].translation, getFrameJacobian,
getFrameClassicalAcceleration) cost 1-2.5 us each from Python, and the cycle needs some
thirty of them; so would reading its per-joint placements, velocities and accelerations
(data.oMi, data.v, data.a are lists, not arrays). The kernel reads arrays only: q, v and
the world-frame joint Jacobians data.J that computeAllTerms fills, and redoes that
algorithm's forward pass (placements, velocities, accelerations at zero vdot) from the
model's tables, read once at construction. It composes as Pinocchio does, operation for
operation (with this Pinocchio build, bit for bit: the controller's outputs did not
change); the tests hold it to Pinocchio's frame algorithms within 1e-12. The helpers are
inlined into the kernel (numba IR): 1.2 us of the kernel's 9.5 were their calls.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numba
import numpy as np
import pinocchio as pin

FREE_FLYER = -1  # joint kinds; 0, 1, 2: revolute about the local x, y, z axis
REVOLUTE_UNALIGNED = 3
_ALIGNED = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2}


@numba.njit(cache=True, inline="always")
def _joint_placement(
    kinds: np.ndarray,
    axes: np.ndarray,
    indices: np.ndarray,
    q: np.ndarray,
    joint_placements: np.ndarray,
    i: int,
    local: np.ndarray,
) -> None:
    """`local[0]` = joint i's placement in its parent joint at q (Pinocchio's liMi: the
    fixed placement times the joint's motion, composed as Pinocchio composes it);
    `local[1, :3]` is scratch. Placements are 4 x 3 blocks: rotation rows, translation."""
    kind, iq, motion = kinds[i], indices[i, 0], local[1]
    if kind == FREE_FLYER:  # Eigen's quaternion to rotation matrix, translation q[:3]
        x, y, z, w = q[iq + 3], q[iq + 4], q[iq + 5], q[iq + 6]
        tx, ty, tz = 2.0 * x, 2.0 * y, 2.0 * z
        twx, twy, twz = tx * w, ty * w, tz * w
        txx, txy, txz = tx * x, ty * x, tz * x
        tyy, tyz, tzz = ty * y, tz * y, tz * z
        motion[0, 0], motion[0, 1], motion[0, 2] = 1.0 - (tyy + tzz), txy - twz, txz + twy
        motion[1, 0], motion[1, 1], motion[1, 2] = txy + twz, 1.0 - (txx + tzz), tyz - twx
        motion[2, 0], motion[2, 1], motion[2, 2] = txz - twy, tyz + twx, 1.0 - (txx + tyy)
        for r in range(3):
            local[0, 3, r] = joint_placements[i, 3, r] + (
                joint_placements[i, r, 0] * q[iq]
                + joint_placements[i, r, 1] * q[iq + 1]
                + joint_placements[i, r, 2] * q[iq + 2]
            )
    else:
        s, c = math.sin(q[iq]), math.cos(q[iq])
        for r in range(3):
            local[0, 3, r] = joint_placements[i, 3, r]
        if kind != REVOLUTE_UNALIGNED:
            # About local axis `kind`, as Pinocchio's TransformRevolute: one column turned from
            # the placement's two, the other their cross product.
            k, m = (kind + 1) % 3, (kind + 2) % 3
            for r in range(3):
                local[0, r, kind] = joint_placements[i, r, kind]
                local[0, r, k] = c * joint_placements[i, r, k] + s * joint_placements[i, r, m]
            for r in range(3):
                a, b = (r + 1) % 3, (r + 2) % 3
                local[0, r, m] = local[0, a, kind] * local[0, b, k] - local[0, b, kind] * local[0, a, k]
            return
        # Pinocchio's toRotationMatrix(axis, cos, sin)
        for r in range(3):
            for k in range(3):
                motion[r, k] = (1.0 - c) * axes[i, r] * axes[i, k]
            motion[r, r] += c
        motion[0, 1] -= s * axes[i, 2]
        motion[1, 0] += s * axes[i, 2]
        motion[0, 2] += s * axes[i, 1]
        motion[2, 0] -= s * axes[i, 1]
        motion[1, 2] -= s * axes[i, 0]
        motion[2, 1] += s * axes[i, 0]
    for r in range(3):
        for k in range(3):
            local[0, r, k] = (
                joint_placements[i, r, 0] * motion[0, k]
                + joint_placements[i, r, 1] * motion[1, k]
                + joint_placements[i, r, 2] * motion[2, k]
            )


@numba.njit(cache=True, inline="always")
def _compose(a: np.ndarray, ia: int, b: np.ndarray, ib: int, out: np.ndarray, io: int) -> None:
    """`out[io]` = a[ia] * b[ib] (placements as 4 x 3 blocks)."""
    for r in range(3):
        out[io, 3, r] = a[ia, 3, r] + (
            a[ia, r, 0] * b[ib, 3, 0] + a[ia, r, 1] * b[ib, 3, 1] + a[ia, r, 2] * b[ib, 3, 2]
        )
        for c in range(3):
            out[io, r, c] = a[ia, r, 0] * b[ib, 0, c] + a[ia, r, 1] * b[ib, 1, c] + a[ia, r, 2] * b[ib, 2, c]


@numba.njit(cache=True, inline="always")
def _act_inverse(placement: np.ndarray, source: np.ndarray, row: int, start: int, out: np.ndarray) -> None:
    """`out` (6) = placement.actInv(m) for a 4 x 3 placement block and the motion m at
    source[row, start : start + 6] (linear, angular): R' (linear - p x angular), R' angular."""
    x, y, z = placement[3, 0], placement[3, 1], placement[3, 2]
    wx, wy, wz = source[row, start + 3], source[row, start + 4], source[row, start + 5]
    lx = source[row, start] - (y * wz - z * wy)
    ly = source[row, start + 1] - (z * wx - x * wz)
    lz = source[row, start + 2] - (x * wy - y * wx)
    for r in range(3):
        out[r] = placement[0, r] * lx + placement[1, r] * ly + placement[2, r] * lz
        out[3 + r] = placement[0, r] * wx + placement[1, r] * wy + placement[2, r] * wz


@numba.njit(cache=True, inline="always")
def _add_joint_velocity(
    kinds: np.ndarray, axes: np.ndarray, indices: np.ndarray, v: np.ndarray, i: int, motions: np.ndarray
) -> None:
    """Joint i's own velocity added into its body's (motions[i, :6], the parent's part
    already there), and motions[i, 6:] = body velocity x joint velocity (the acceleration
    at zero vdot the joint adds), in Pinocchio's operation order for each joint kind."""
    kind, iv = kinds[i], indices[i, 1]
    if kind == FREE_FLYER:
        for r in range(6):
            motions[i, r] = v[iv + r] + motions[i, r]
        for r in range(3):  # (v_lin x rate_w + w x rate_v, w x rate_w)
            a, b = (r + 1) % 3, (r + 2) % 3
            motions[i, 6 + r] = (motions[i, a] * v[iv + 3 + b] - motions[i, b] * v[iv + 3 + a]) + (
                motions[i, 3 + a] * v[iv + b] - motions[i, 3 + b] * v[iv + a]
            )
            motions[i, 9 + r] = motions[i, 3 + a] * v[iv + 3 + b] - motions[i, 3 + b] * v[iv + 3 + a]
        return
    w = v[iv]
    if kind == REVOLUTE_UNALIGNED:
        for r in range(3):
            motions[i, 3 + r] = axes[i, r] * w + motions[i, 3 + r]
        for r in range(3):  # (v_lin x axis) w, (v_ang x axis) w
            a, b = (r + 1) % 3, (r + 2) % 3
            motions[i, 6 + r] = (motions[i, a] * axes[i, b] - motions[i, b] * axes[i, a]) * w
            motions[i, 9 + r] = (motions[i, 3 + a] * axes[i, b] - motions[i, 3 + b] * axes[i, a]) * w
        return
    motions[i, 3 + kind] = w + motions[i, 3 + kind]
    k, m = (kind + 1) % 3, (kind + 2) % 3  # v x (w e_kind): component k is w v_m, component m is -w v_k
    for part in range(0, 6, 3):
        motions[i, 6 + part + kind] = 0.0
        motions[i, 6 + part + k] = w * motions[i, part + m]
        motions[i, 6 + part + m] = -w * motions[i, part + k]


@numba.njit(cache=True)
def frame_kinematics(
    q: np.ndarray,
    v: np.ndarray,
    joint_jacobians: np.ndarray,
    parents: np.ndarray,
    kinds: np.ndarray,
    axes: np.ndarray,
    indices: np.ndarray,
    joint_placements: np.ndarray,
    frame_joints: np.ndarray,
    frame_placements: np.ndarray,
    supports: np.ndarray,
    joints: np.ndarray,
    motions: np.ndarray,
    placements: np.ndarray,
    jacobians: np.ndarray,
    drifts: np.ndarray,
) -> None:
    """Each frame's world placement (4 x 3 block: rotation, then translation row), its
    6 x nv Jacobian in the world-aligned frame at its origin (linear rows first), and its
    drift Jdot v (classical acceleration at zero vdot, same frame). `joint_jacobians` is
    Pinocchio's data.J at q; `indices` holds each joint's idx_q and idx_v; the columns of
    `jacobians` outside a frame's support (`supports`, a mask) stay as they are (zero).
    `joints` (world placements) and `motions` (body velocity, then acceleration at zero
    vdot, in the body frame) are per-joint scratch, as Pinocchio's oMi, v and a."""
    local = np.empty((2, 4, 3))
    moved = np.empty(6)
    for i in range(1, parents.size):
        parent = parents[i]
        _joint_placement(kinds, axes, indices, q, joint_placements, i, local)
        if parent > 0:
            _compose(joints, parent, local, 0, joints, i)
            _act_inverse(local[0], motions, parent, 0, moved)
            motions[i, :6] = moved
        else:
            joints[i] = local[0]
            motions[i, :6] = 0.0
        _add_joint_velocity(kinds, axes, indices, v, i, motions)
        if parent > 0:
            _act_inverse(local[0], motions, parent, 6, moved)
            for r in range(6):
                motions[i, 6 + r] += moved[r]
    frame_motion = np.empty((2, 6))
    for f in range(frame_joints.size):
        joint = frame_joints[f]
        _compose(joints, joint, frame_placements, f, placements, f)
        x, y, z = placements[f, 3, 0], placements[f, 3, 1], placements[f, 3, 2]
        for c in range(v.size):
            if supports[f, c]:  # shifted from the world origin to the frame: linear -= p x angular
                wx, wy, wz = joint_jacobians[3, c], joint_jacobians[4, c], joint_jacobians[5, c]
                jacobians[f, 0, c] = joint_jacobians[0, c] - (y * wz - z * wy)
                jacobians[f, 1, c] = joint_jacobians[1, c] - (z * wx - x * wz)
                jacobians[f, 2, c] = joint_jacobians[2, c] - (x * wy - y * wx)
                jacobians[f, 3, c], jacobians[f, 4, c], jacobians[f, 5, c] = wx, wy, wz
        # Pinocchio's getFrameVelocity / getFrameAcceleration (world-aligned) of the body's
        # motions, R (linear + angular x t) and R angular, then classical: + w x v. Eigen's
        # vectorized R u sums rows 0 and 1 left to right, row 2 as u0 + (u1 + u2).
        tx, ty, tz = frame_placements[f, 3, 0], frame_placements[f, 3, 1], frame_placements[f, 3, 2]
        for m in range(2):
            s = 6 * m
            ax, ay, az = motions[joint, s + 3], motions[joint, s + 4], motions[joint, s + 5]
            lx = motions[joint, s] + (ay * tz - az * ty)
            ly = motions[joint, s + 1] + (az * tx - ax * tz)
            lz = motions[joint, s + 2] + (ax * ty - ay * tx)
            for r in range(2):
                frame_motion[m, r] = joints[joint, r, 0] * lx + joints[joint, r, 1] * ly + joints[joint, r, 2] * lz
                frame_motion[m, 3 + r] = joints[joint, r, 0] * ax + joints[joint, r, 1] * ay + joints[joint, r, 2] * az
            frame_motion[m, 2] = joints[joint, 2, 0] * lx + (joints[joint, 2, 1] * ly + joints[joint, 2, 2] * lz)
            frame_motion[m, 5] = joints[joint, 2, 0] * ax + (joints[joint, 2, 1] * ay + joints[joint, 2, 2] * az)
        for r in range(3):
            a, b = (r + 1) % 3, (r + 2) % 3
            drifts[f, r] = frame_motion[1, r] + (
                frame_motion[0, 3 + a] * frame_motion[0, b] - frame_motion[0, 3 + b] * frame_motion[0, a]
            )
            drifts[f, 3 + r] = frame_motion[1, 3 + r]


class FrameView(NamedTuple):
    """One frame's slices of the FrameKinematics arrays (views, rewritten each update)."""

    rotation: np.ndarray  # 3 x 3, frame in world
    position: np.ndarray  # [m] frame origin in world
    jacobian: np.ndarray  # 6 x nv, world-aligned, linear rows first
    drift: np.ndarray  # Jdot v [m/s^2, rad/s^2], world-aligned


class FrameKinematics:
    """The kernel's model tables and output arrays for a fixed set of frames."""

    def __init__(self, model: pin.Model, frames: Sequence[int]) -> None:
        njoints, nv = model.njoints, model.nv
        self._parents = np.array(model.parents, dtype=np.int64)
        self._kinds = np.zeros(njoints, dtype=np.int64)
        self._axes = np.zeros((njoints, 3))
        self._indices = np.array([(joint.idx_q, joint.idx_v) for joint in model.joints], dtype=np.int64)
        self._joint_placements = np.zeros((njoints, 4, 3))
        for i in range(1, njoints):
            name = model.joints[i].shortname()
            if name == "JointModelFreeFlyer":
                self._kinds[i] = FREE_FLYER
            elif name in _ALIGNED:
                self._kinds[i] = _ALIGNED[name]
            elif name == "JointModelRevoluteUnaligned":
                self._kinds[i] = REVOLUTE_UNALIGNED
                self._axes[i] = model.joints[i].extract().axis
            else:
                raise ValueError(f"joint {model.names[i]}: {name} is not supported")
            self._joint_placements[i] = _block(model.jointPlacements[i])
        self._frame_joints = np.array([model.frames[f].parentJoint for f in frames], dtype=np.int64)
        self._frame_placements = np.array([_block(model.frames[f].placement) for f in frames]).reshape(-1, 4, 3)
        self._supports = np.zeros((len(frames), nv), dtype=np.bool_)
        for f, joint in enumerate(self._frame_joints):
            for support in model.supports[int(joint)][1:]:
                start = model.joints[support].idx_v
                self._supports[f, start : start + model.joints[support].nv] = True
        self._joints = np.zeros((njoints, 4, 3))
        self._motions = np.zeros((njoints, 12))
        self.placements = np.zeros((len(frames), 4, 3))
        self.jacobians = np.zeros((len(frames), 6, nv))
        self.drifts = np.zeros((len(frames), 6))
        self.views = tuple(
            FrameView(self.placements[f, :3], self.placements[f, 3], self.jacobians[f], self.drifts[f])
            for f in range(len(frames))
        )

    def update(self, q: np.ndarray, v: np.ndarray, joint_jacobians: np.ndarray) -> None:
        """The frames at (q, v); `joint_jacobians` is Pinocchio's data.J after a joint
        Jacobian pass at q (computeAllTerms, computeJointJacobians)."""
        frame_kinematics(
            q, v, joint_jacobians, self._parents, self._kinds, self._axes, self._indices, self._joint_placements,
            self._frame_joints, self._frame_placements, self._supports, self._joints, self._motions,
            self.placements, self.jacobians, self.drifts,
        )  # fmt: skip


def _block(placement: pin.SE3) -> np.ndarray:
    """A placement as the kernel's 4 x 3 block: rotation rows, then the translation."""
    return np.vstack((placement.rotation, placement.translation))
