"""The stance legs' set-points are made consistent with one rigid base motion over fixed
contacts: checked against Pinocchio (the contacts of the displaced configuration stay put
to second order), against a numpy least-squares reference, and in the controller's
commands."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from wbc_references import contact_point_model

from curtainbot_wbc.desired_state import project_stance_legs
from curtainbot_wbc.dynamics import RobotState, WholeBodyDynamics

STANCES = ((0, 1, 2, 3, 4, 5), (0, 2, 4), (1, 3, 5), (0, 1, 3, 4), (0, 1, 2, 4, 5))


@pytest.fixture(scope="module")
def dynamics(robot) -> WholeBodyDynamics:
    return WholeBodyDynamics(robot)


@dataclasses.dataclass
class Problem:
    q: np.ndarray  # Pinocchio configuration
    joint_q: np.ndarray  # canonical joint positions
    jacobian: np.ndarray  # stance contacts' rows
    joints: np.ndarray  # stance legs' joints, canonical
    columns: np.ndarray  # and their Jacobian columns


def _contact_jacobian(dynamics: WholeBodyDynamics, stance: tuple[int, ...]) -> np.ndarray:
    """The stance feet's contact rows (3 per foot) at the last update."""
    jacobian = np.zeros((3 * len(stance), dynamics.nv))
    drift, centres = np.zeros(3 * len(stance)), np.zeros((len(stance), 3))
    dynamics.contact_rows(np.array(stance, dtype=np.int64), jacobian, drift, centres)
    return jacobian


def _problem(dynamics: WholeBodyDynamics, stance: tuple[int, ...], seed: int) -> Problem:
    """A random configuration near standing, the contact rows of its stance feet."""
    rng = np.random.default_rng(seed)
    robot = dynamics.robot
    joints = np.array([[robot.joint_names.index(n) for n in robot.legs[leg].joint_names] for leg in stance])
    limits = np.array([[j.lower, j.upper] for j in robot.joints])
    joint_q = limits.mean(axis=1) + 0.3 * (limits[:, 1] - limits[:, 0]) * rng.uniform(-1.0, 1.0, len(robot.joints))
    quaternion = pin.Quaternion(pin.rpy.rpyToMatrix(*rng.uniform(-0.2, 0.2, 3))).coeffs()
    state = RobotState(rng.uniform(-1.0, 1.0, 3), quaternion, np.zeros(3), np.zeros(3), joint_q, np.zeros(joint_q.size))
    q, v = dynamics.configuration(state)
    dynamics.update(q, v)
    jacobian = _contact_jacobian(dynamics, stance)
    return Problem(q, joint_q, jacobian, joints, dynamics.v_index[joints])


def _unbounded(n: int) -> tuple[np.ndarray, np.ndarray]:
    return np.full(n, -np.inf), np.full(n, np.inf)


def _displacement(problem: Problem, desired: np.ndarray, nv: int) -> np.ndarray:
    """The generalized displacement [base (zero), joints] of desired - measured."""
    dv = np.zeros(nv)
    dv[problem.columns.ravel()] = (desired - problem.joint_q)[problem.joints.ravel()]
    return dv


def _inconsistency(problem: Problem, desired: np.ndarray, nv: int) -> float:
    """Residual of the best base displacement explaining the legs' offsets [m] (numpy lstsq)."""
    legs = problem.jacobian @ _displacement(problem, desired, nv)
    base = problem.jacobian[:, :6]
    fit, *_ = np.linalg.lstsq(base, -legs, rcond=None)
    return float(np.linalg.norm(base @ fit + legs))


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), stance=st.sampled_from(STANCES))
def test_projected_offsets_hold_every_contact_still_to_second_order(dynamics, seed: int, stance) -> None:
    """Displace the configuration by the projected offsets and the base motion they imply:
    Pinocchio's material contact points move by O(eps^2); by the raw offsets, by O(eps)."""
    problem = _problem(dynamics, stance, seed)
    rng = np.random.default_rng(seed + 1)
    n = problem.joint_q.size
    eps = 1e-3
    raw = problem.joint_q + eps * rng.normal(size=n)
    desired = raw.copy()
    assert project_stance_legs(
        desired, problem.joint_q, problem.jacobian, problem.joints, problem.columns, *_unbounded(n)
    )
    # The base displacement the projected legs imply (exact: their residual is zero).
    legs = problem.jacobian @ _displacement(problem, desired, dynamics.nv)
    base, *_ = np.linalg.lstsq(problem.jacobian[:, :6], -legs, rcond=None)
    model, data, contacts = contact_point_model(dynamics, problem.q)

    def contact_motion(joint_desired: np.ndarray, base_motion: np.ndarray) -> float:
        dv = _displacement(problem, joint_desired, dynamics.nv)
        dv[:6] = base_motion
        moved = pin.integrate(model, problem.q, dv)
        before, after = model.createData(), model.createData()
        pin.framesForwardKinematics(model, before, problem.q)
        pin.framesForwardKinematics(model, after, moved)
        return max(
            np.linalg.norm(after.oMf[contacts[leg]].translation - before.oMf[contacts[leg]].translation)
            for leg in stance
        )

    assert contact_motion(desired, base) < 50.0 * eps**2
    # The raw offsets: no base motion explains them to better than first order.
    raw_legs = problem.jacobian @ _displacement(problem, raw, dynamics.nv)
    raw_base, *_ = np.linalg.lstsq(problem.jacobian[:, :6], -raw_legs, rcond=None)
    assert contact_motion(raw, raw_base) > 1e-2 * eps
    del data


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), stance=st.sampled_from(STANCES))
def test_projection_is_the_least_squares_base_fit(dynamics, seed: int, stance) -> None:
    """The base displacement is numpy's least-squares fit of the legs' contact
    displacements; each leg then undoes it exactly; other joints are left alone."""
    problem = _problem(dynamics, stance, seed)
    rng = np.random.default_rng(seed + 2)
    n, jc = problem.joint_q.size, problem.jacobian
    raw = problem.joint_q + 1e-2 * rng.normal(size=n)
    legs = jc @ _displacement(problem, raw, dynamics.nv)
    base, *_ = np.linalg.lstsq(jc[:, :6], -legs, rcond=None)
    expected = raw.copy()
    for k in range(len(stance)):
        rows = slice(3 * k, 3 * k + 3)
        expected[problem.joints[k]] = problem.joint_q[problem.joints[k]] + np.linalg.solve(
            jc[rows][:, problem.columns[k]], -jc[rows, :6] @ base
        )
    desired = raw.copy()
    assert project_stance_legs(desired, problem.joint_q, jc, problem.joints, problem.columns, *_unbounded(n))
    np.testing.assert_allclose(desired, expected, rtol=1e-9, atol=1e-13)
    assert _inconsistency(problem, desired, dynamics.nv) < 1e-12
    assert _inconsistency(problem, raw, dynamics.nv) > 1e-4
    # Projecting a consistent set changes nothing.
    again = desired.copy()
    project_stance_legs(again, problem.joint_q, jc, problem.joints, problem.columns, *_unbounded(n))
    np.testing.assert_allclose(again, desired, rtol=0.0, atol=1e-14)


def test_projection_clamps_to_the_limits_and_refuses_a_singular_leg(dynamics) -> None:
    problem = _problem(dynamics, (0, 2, 4), seed=3)
    n, jc = problem.joint_q.size, problem.jacobian
    raw = problem.joint_q + 1e-2 * np.random.default_rng(4).normal(size=n)
    free = raw.copy()
    project_stance_legs(free, problem.joint_q, jc, problem.joints, problem.columns, *_unbounded(n))
    upper = np.full(n, np.inf)
    upper[problem.joints[0, 0]] = free[problem.joints[0, 0]] - 1e-3
    clamped = raw.copy()
    assert project_stance_legs(
        clamped, problem.joint_q, jc, problem.joints, problem.columns, np.full(n, -np.inf), upper
    )
    assert clamped[problem.joints[0, 0]] == upper[problem.joints[0, 0]]
    # A leg whose contact Jacobian has lost rank (a stretched knee, say): nothing changes.
    singular = jc.copy()
    singular[0:3, problem.columns[0, 2]] = singular[0:3, problem.columns[0, 1]]
    untouched = raw.copy()
    assert not project_stance_legs(
        untouched, problem.joint_q, singular, problem.joints, problem.columns, *_unbounded(n)
    )
    np.testing.assert_array_equal(untouched, raw)


@pytest.mark.timeout(60)
@pytest.mark.parametrize("swing", [(), (1, 3, 5)])
def test_controller_commands_consistent_stance_legs(
    make_controller, standing_state, rest_targets, robot, swing
) -> None:
    """Six feet and tripod, the base moving: the commanded stance legs' positions and
    velocities are explained by one base motion with every stance contact still."""
    controller = make_controller()
    state = dataclasses.replace(
        standing_state,
        base_linear_velocity=np.array([0.05, -0.02, 0.01]),
        base_angular_velocity=np.array([0.0, 0.02, 0.05]),
    )
    targets = rest_targets(controller, state, swing=swing)
    targets.trunk = dataclasses.replace(targets.trunk, position=targets.trunk.position + np.array([0.02, 0.01, -0.01]))
    for _ in range(5):
        command = controller.step(state, targets)
        assert not command.fallback_active, command.fallback_reason
    stance = tuple(i for i in range(6) if i not in swing)
    dyn = controller.dynamics
    dyn.update(*dyn.configuration(state))
    jacobian = _contact_jacobian(dyn, stance)
    joints = np.array([[robot.joint_names.index(n) for n in robot.legs[leg].joint_names] for leg in stance])
    positions = Problem(np.zeros(0), state.joint_positions, jacobian, joints, dyn.v_index[joints])
    velocities = dataclasses.replace(positions, joint_q=np.zeros(state.joint_positions.size))
    assert _inconsistency(positions, command.joint_positions, dyn.nv) < 1e-12
    assert _inconsistency(velocities, command.joint_velocities, dyn.nv) < 1e-12
    assert np.abs(command.joint_velocities).max() > 1e-3  # the legs do move
