"""Module torque allocation against an independent QP solution, its limits and the P = Q symmetry."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize

from curtainbot_hydraulics.exceptions import AllocationError
from curtainbot_hydraulics.torque_allocation import allocate_torque
from curtainbot_model.config import RobotConfig
from curtainbot_model.cylinder_set import CylinderSet

MODULES = ("manip_1", "manip_2", "manip_3")


def _module(robot: RobotConfig, joint: str, theta: float):
    cs = CylinderSet(robot)
    members = [c for c, spec in enumerate(robot.cylinders) if spec.joint == joint]
    q = np.array([0.5 * (j.lower + j.upper) for j in robot.joints])
    q[robot.joint_names.index(joint)] = theta
    arms = cs.moment_arms(q)[members]
    lower, upper = cs.torque_limits(q)
    j = robot.joint_names.index(joint)
    return arms, cs.max_push_force[members], cs.max_pull_force[members], lower[j], upper[j], members


def _reference(torque, arms, push, pull):
    """The same problem solved by SLSQP, in utilizations u = F / c (well scaled):
    min sum u^2, sum m c u = tau, -pull <= c u <= push."""
    direction = np.sign(arms * torque)
    capacity = np.where(direction > 0, push, pull)
    lever = arms * capacity / abs(torque)
    result = minimize(
        lambda u: np.sum(u**2),
        np.zeros(len(arms)),
        jac=lambda u: 2 * u,
        constraints=[{"type": "eq", "fun": lambda u: lever @ u - np.sign(torque), "jac": lambda u: lever}],
        bounds=list(zip(-pull / capacity, push / capacity)),
        method="SLSQP",
        options={"ftol": 1e-15, "maxiter": 500},
    )
    assert result.success, result.message
    return result.x * capacity


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(module=st.sampled_from(MODULES), theta=st.floats(-0.45, 0.45), fraction=st.floats(-0.98, 0.98))
def test_feasible_torques_are_met_exactly_and_match_the_reference(robot, module, theta, fraction) -> None:
    arms, push, pull, lower, upper, _ = _module(robot, module, theta)
    torque = fraction * (upper if fraction > 0 else -lower)
    assume(abs(torque) > 1e-3)
    result = allocate_torque(torque, arms, push, pull)
    assert not result.saturated
    assert result.torque == pytest.approx(torque, rel=1e-9, abs=1e-6)
    assert np.all(result.forces <= push * (1 + 1e-12)) and np.all(result.forces >= -pull * (1 + 1e-12))
    np.testing.assert_allclose(result.forces, _reference(torque, arms, push, pull), rtol=1e-4, atol=1e-3 * np.max(push))
    # P and Q (the last two of the module) carry the same force; KL works against them in sign.
    assert result.forces[1] == pytest.approx(result.forces[2], rel=1e-9, abs=1e-6)
    if torque != 0.0:
        assert np.sign(result.forces[0]) == -np.sign(result.forces[1])


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    module=st.sampled_from(MODULES),
    theta=st.floats(-0.45, 0.45),
    factor=st.floats(1.01, 10.0),
    sign=st.sampled_from([-1, 1]),
)
def test_infeasible_torques_saturate_at_the_modules_capacity(robot, module, theta, factor, sign) -> None:
    arms, push, pull, lower, upper, _ = _module(robot, module, theta)
    bound = upper if sign > 0 else lower
    result = allocate_torque(factor * bound, arms, push, pull)
    assert result.saturated
    assert result.torque == pytest.approx(bound, rel=1e-9)  # CylinderSet.torque_limits: the independent bound
    assert np.all(result.forces <= push * (1 + 1e-12)) and np.all(result.forces >= -pull * (1 + 1e-12))


def test_water_filling_holds_a_saturated_cylinder_at_its_limit() -> None:
    arms = np.array([0.10, 0.01])  # a long and a short lever, same cylinder
    push, pull = np.array([1000.0, 1000.0]), np.array([800.0, 800.0])
    result = allocate_torque(105.0, arms, push, pull)  # equal utilization would overload the long lever
    assert not result.saturated
    assert result.forces == pytest.approx([1000.0, 500.0])  # long lever at its limit, the short one takes 5 N m
    assert allocate_torque(0.0, arms, push, pull).forces == pytest.approx([0.0, 0.0])
    with pytest.raises(AllocationError):
        allocate_torque(10.0, np.zeros(2), push, pull)
