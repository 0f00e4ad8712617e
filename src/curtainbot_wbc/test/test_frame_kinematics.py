"""The frame kernel against Pinocchio's own frame algorithms on fresh data: placements
(updateFramePlacements), world-aligned Jacobians (getFrameJacobian) and drifts
(getFrameClassicalAcceleration after forwardKinematics(q, v, 0)), for random states of
the robot and of a model with every joint kind the kernel supports."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from curtainbot_wbc.dynamics import WholeBodyDynamics
from curtainbot_wbc.frame_kinematics import FrameKinematics, FrameView

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
SETTINGS = settings(max_examples=30, deadline=None)


def _check_against_pinocchio(model: pin.Model, frame: int, view: FrameView, q: np.ndarray, v: np.ndarray) -> None:
    data = model.createData()
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    pin.updateFramePlacements(model, data)
    pin.computeJointJacobians(model, data, q)
    placement = data.oMf[frame]
    np.testing.assert_allclose(view.rotation, placement.rotation, rtol=0.0, atol=1e-14)
    np.testing.assert_allclose(view.position, placement.translation, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(view.jacobian, pin.getFrameJacobian(model, data, frame, LWA), rtol=1e-13, atol=1e-13)
    drift = pin.getFrameClassicalAcceleration(model, data, frame, LWA).vector
    np.testing.assert_allclose(view.drift, drift, rtol=1e-12, atol=1e-12)
    assert np.abs(drift).max() > 1e-3  # v != 0: a drift the test can tell apart from zero


@pytest.fixture(scope="module")
def dynamics(robot) -> WholeBodyDynamics:
    return WholeBodyDynamics(robot)


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1))
@example(seed=238)  # a zero entry of crba's matrix at 1e-12 in computeAllTerms' (1246 kg on the diagonal)
def test_the_robots_terms_after_update_are_pinocchios(dynamics: WholeBodyDynamics, seed: int) -> None:
    """Through update() (the kernel reads computeAllTerms' data.J; the mass matrix,
    nonlinear effects and centre of mass are views read once): every foot, base_link and
    ee_link, the base anywhere and tilted, joints inside their limits."""
    rng = np.random.default_rng(seed)
    model = dynamics.model
    q = pin.neutral(model)
    q[:3] = rng.uniform(-2.0, 2.0, 3)
    q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(*rng.uniform(-np.pi, np.pi, 3))).coeffs()
    q[dynamics.q_index] = [rng.uniform(j.lower, j.upper) for j in dynamics.robot.joints]
    v = rng.uniform(-1.5, 1.5, model.nv)
    dynamics.update(q, v)
    for frame in (*dynamics.foot_frames, dynamics.base_frame, dynamics.ee_frame):
        _check_against_pinocchio(model, frame, dynamics.frame(frame), q, v)
    data = model.createData()
    upper = pin.crba(model, data, q)
    # computeAllTerms and crba sum in different orders: rounding at the matrix's scale.
    scale = np.abs(upper).max()
    np.testing.assert_allclose(
        dynamics.mass_matrix, np.triu(upper) + np.triu(upper, 1).T, rtol=1e-12, atol=1e-13 * scale
    )
    np.testing.assert_allclose(
        dynamics.nonlinear_effects, pin.nonLinearEffects(model, data, q, v), rtol=1e-12, atol=1e-10
    )
    np.testing.assert_allclose(dynamics.center_of_mass(), pin.centerOfMass(model, data, q), rtol=1e-13, atol=1e-13)


def _every_joint_kind(seed: int) -> tuple[pin.Model, list[int]]:
    """A free flyer, then a branch of RX, RY, RZ and unaligned revolute joints, a second
    free flyer on it and a branch from the base; random placements and inertias; one
    frame per joint at a random placement."""
    rng = np.random.default_rng(seed)
    model = pin.Model()

    def placement() -> pin.SE3:
        rotation = pin.rpy.rpyToMatrix(*rng.uniform(-np.pi, np.pi, 3))
        return pin.SE3(rotation, rng.uniform(-0.5, 0.5, 3))

    axis = rng.normal(size=3)
    kinds = [
        (0, pin.JointModelFreeFlyer()),
        (1, pin.JointModelRX()),
        (2, pin.JointModelRY()),
        (3, pin.JointModelRZ()),
        (4, pin.JointModelRevoluteUnaligned(*(axis / np.linalg.norm(axis)))),
        (5, pin.JointModelFreeFlyer()),
        (6, pin.JointModelRY()),
        (1, pin.JointModelRZ()),
        (8, pin.JointModelRX()),
    ]
    frames = []
    for i, (parent, joint) in enumerate(kinds, start=1):
        index = model.addJoint(parent, joint, placement(), f"joint_{i}")
        model.appendBodyToJoint(index, pin.Inertia.Random(), pin.SE3.Identity())
        frames.append(model.addFrame(pin.Frame(f"frame_{i}", index, placement(), pin.FrameType.OP_FRAME)))
    return model, frames


@SETTINGS
@given(seed=st.integers(0, 2**32 - 1))
def test_every_joint_kind_is_pinocchios(seed: int) -> None:
    model, frames = _every_joint_kind(seed)
    rng = np.random.default_rng(seed)
    q = pin.randomConfiguration(model, -np.full(model.nq, 2.0), np.full(model.nq, 2.0))
    v = rng.uniform(-1.5, 1.5, model.nv)
    kinematics = FrameKinematics(model, frames)
    data = model.createData()
    pin.computeAllTerms(model, data, q, v)
    kinematics.update(q, v, data.J)
    for frame, view in zip(frames, kinematics.views):
        _check_against_pinocchio(model, frame, view, q, v)
        # Outside the frame's support (the other branch) its Jacobian columns are zero.
        support = model.supports[model.frames[frame].parentJoint]
        columns = [
            c for j in support[1:] for c in range(model.joints[j].idx_v, model.joints[j].idx_v + model.joints[j].nv)
        ]
        assert (np.delete(view.jacobian, columns, axis=1) == 0.0).all()


def test_an_unsupported_joint_is_refused() -> None:
    model = pin.Model()
    model.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), "slider")
    with pytest.raises(ValueError, match="JointModelPX"):
        FrameKinematics(model, [0])
