"""Leg kinematics against Pinocchio on the generated URDF, finite differences, and the
paper's eqs. 18 and 20 (with the errata the README documents)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from model_fixtures import full_configuration

from curtainbot_model.config import RobotConfig
from curtainbot_model.exceptions import JointLimitError, SingularConfigurationError, UnreachableError
from curtainbot_model.leg_kinematics import LegKinematics

LEG_INDEX = st.integers(min_value=0, max_value=5)
UNIT = st.floats(min_value=0.0, max_value=1.0)


def _q_in_limits(leg: LegKinematics, fractions: tuple[float, float, float]) -> np.ndarray:
    return leg.lower + np.asarray(fractions) * (leg.upper - leg.lower)


def paper_inverse_kinematics(p: np.ndarray, a1: float, a2: float, a3: float) -> np.ndarray:
    """Eq. 20 exactly as printed (arctan, arcsin)."""
    px, py, pz = p
    tau = px**2 + py**2 + pz**2 - 2 * a1 * math.sqrt(px**2 + py**2)
    root = math.sqrt(tau + a1**2)
    t1 = math.atan(py / px)
    t2 = math.asin(pz / root) + math.acos((tau + a1**2 + a2**2 - a3**2) / (2 * a2 * root))
    t3 = -math.acos((tau + a1**2 - a2**2 - a3**2) / (2 * a2 * a3))
    return np.array([t1, t2, t3])


@settings(max_examples=150, deadline=None)
@given(index=LEG_INDEX, fractions=st.tuples(UNIT, UNIT, UNIT))
def test_forward_kinematics_matches_pinocchio(pin_model: pin.Model, config: RobotConfig, index: int, fractions) -> None:
    leg = LegKinematics(config.legs[index])
    q_leg = _q_in_limits(leg, fractions)
    data = pin_model.createData()
    q = full_configuration(pin_model, dict(zip(leg.spec.joint_names, q_leg)))
    pin.framesForwardKinematics(pin_model, data, q)  # base at the origin: world = base_link
    expected = data.oMf[pin_model.getFrameId(leg.spec.foot_frame)].translation
    np.testing.assert_allclose(leg.foot_position_in_base(q_leg), expected, atol=1e-12)


@settings(max_examples=150, deadline=None)
@given(index=LEG_INDEX, fractions=st.tuples(UNIT, UNIT, UNIT))
def test_jacobian_matches_pinocchio_and_finite_differences(
    pin_model: pin.Model, config: RobotConfig, index: int, fractions
) -> None:
    leg = LegKinematics(config.legs[index])
    q_leg = _q_in_limits(leg, fractions)
    jacobian = leg.jacobian_in_base(q_leg)
    step = 1e-6
    numeric = np.column_stack(
        [
            (leg.foot_position_in_base(q_leg + step * e) - leg.foot_position_in_base(q_leg - step * e)) / (2 * step)
            for e in np.eye(3)
        ]
    )
    np.testing.assert_allclose(jacobian, numeric, atol=1e-8)
    data = pin_model.createData()
    q = full_configuration(pin_model, dict(zip(leg.spec.joint_names, q_leg)))
    frame = pin_model.getFrameId(leg.spec.foot_frame)
    full = pin.computeFrameJacobian(pin_model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
    columns = [pin_model.joints[pin_model.getJointId(n)].idx_v for n in leg.spec.joint_names]
    np.testing.assert_allclose(jacobian, full[:3, columns], atol=1e-12)


@settings(max_examples=300, deadline=None)
@given(index=LEG_INDEX, fractions=st.tuples(UNIT, UNIT, UNIT))
def test_inverse_of_forward_is_identity_over_the_workspace(config: RobotConfig, index: int, fractions) -> None:
    leg = LegKinematics(config.legs[index])
    q_leg = _q_in_limits(leg, fractions)
    foot = leg.foot_position_in_base(q_leg)
    reach = leg.a1 + leg.a2 * math.cos(q_leg[1]) + leg.a3 * math.cos(q_leg[1] + q_leg[2])
    # The foot must lie outward of the coxa axis for t1 to be the one it came from.
    assume(reach > 1e-3)
    np.testing.assert_allclose(leg.inverse_in_base(foot), q_leg, atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(x=st.floats(-2.5, 2.5), y=st.floats(-2.5, 2.5), z=st.floats(-2.5, 2.5))
def test_inverse_never_returns_nan(config: RobotConfig, x: float, y: float, z: float) -> None:
    """Any target gets a solution that lands on it, or a clear exception: never a NaN."""
    leg = LegKinematics(config.legs[0])
    target = np.array([x, y, z])
    try:
        q_leg = leg.inverse_in_leg(target, check_limits=False)
    except (UnreachableError, SingularConfigurationError):
        return
    assert np.all(np.isfinite(q_leg))
    np.testing.assert_allclose(leg.foot_position_in_leg(q_leg), target, atol=1e-7)


def test_unreachable_singular_and_limit_errors(config: RobotConfig) -> None:
    leg = LegKinematics(config.legs[0])
    with pytest.raises(UnreachableError, match="reachable is"):
        leg.inverse_in_leg(np.array([leg.a1 + leg.a2 + leg.a3 + 0.01, 0.0, 0.0]))
    with pytest.raises(SingularConfigurationError, match="stretches or folds"):
        leg.inverse_in_leg(np.array([leg.a1 + leg.a2 + leg.a3, 0.0, 0.0]), check_limits=False)
    with pytest.raises(SingularConfigurationError, match="coxa axis"):
        leg.inverse_in_leg(np.array([0.0, 0.0, -0.8]))
    with pytest.raises(UnreachableError, match="non-finite"):
        leg.inverse_in_leg(np.array([np.nan, 0.0, -0.8]))
    with pytest.raises(JointLimitError) as error:
        leg.inverse_in_leg(leg.foot_position_in_leg(np.array([1.0, 0.35, -1.9])))  # coxa past 0.6 rad
    assert error.value.joint == "leg1_coxa"


def test_paper_forward_kinematics_eq_18_is_the_dh_product(config: RobotConfig) -> None:
    """Eq. 18 equals the product of eqs. 14-16 (the D-H matrices as printed)."""
    leg = LegKinematics(config.legs[0])
    a1, a2, a3 = leg.a1, leg.a2, leg.a3

    def dh(theta: float, a: float, alpha: float) -> np.ndarray:
        ct, st_, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
        return np.array(
            [[ct, -st_ * ca, st_ * sa, a * ct], [st_, ct * ca, -ct * sa, a * st_], [0, sa, ca, 0], [0, 0, 0, 1]]
        )

    for q_leg in np.random.default_rng(3).uniform(leg.lower, leg.upper, size=(50, 3)):
        transform = dh(q_leg[0], a1, math.pi / 2) @ dh(q_leg[1], a2, 0) @ dh(q_leg[2], a3, 0)
        np.testing.assert_allclose(transform[:3, 3], leg.foot_position_in_leg(q_leg), atol=1e-12)


def test_paper_inverse_eq_20_agrees_when_the_foot_is_outward_and_ahead(config: RobotConfig) -> None:
    leg = LegKinematics(config.legs[0])
    for q_leg in np.random.default_rng(4).uniform(leg.lower, leg.upper, size=(200, 3)):
        foot = leg.foot_position_in_leg(q_leg)
        if math.hypot(foot[0], foot[1]) > leg.a1 and foot[0] > 0:
            np.testing.assert_allclose(paper_inverse_kinematics(foot, leg.a1, leg.a2, leg.a3), q_leg, atol=1e-9)


def test_erratum_eq_20_arcsin_fails_inside_the_coxa_radius(config: RobotConfig) -> None:
    """Foot between the coxa axis and the femur joint (r < a1): arcsin picks the mirrored
    femur angle; atan2(Pz, r - a1) does not."""
    leg = LegKinematics(config.legs[0])
    q_leg = np.array([0.2, -0.3, -2.4])  # tibia folded back: the foot tucks under the coxa
    foot = leg.foot_position_in_leg(q_leg)
    assert math.hypot(foot[0], foot[1]) < leg.a1
    paper = paper_inverse_kinematics(foot, leg.a1, leg.a2, leg.a3)
    assert np.linalg.norm(leg.foot_position_in_leg(paper) - foot) > 0.05
    np.testing.assert_allclose(leg.inverse_in_leg(foot), q_leg, atol=1e-9)


def test_erratum_eq_20_arctan_loses_the_quadrant(config: RobotConfig) -> None:
    """A target behind the coxa (Px < 0): arctan(Py/Px) points the leg the wrong way."""
    leg = LegKinematics(config.legs[0])
    target = np.array([-0.9, -0.3, -0.7])
    paper = paper_inverse_kinematics(target, leg.a1, leg.a2, leg.a3)
    assert np.linalg.norm(leg.foot_position_in_leg(paper) - target) > 1.0
    ours = leg.inverse_in_leg(target, check_limits=False)
    np.testing.assert_allclose(leg.foot_position_in_leg(ours), target, atol=1e-9)
