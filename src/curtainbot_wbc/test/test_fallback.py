"""Bad input and failed solves never produce a non-finite command: the last good command
is held, the reason reported, failed solves counted."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin

from curtainbot_wbc.desired_state import project_stance_legs
from curtainbot_wbc.dynamics import RobotState


def _finite(command) -> bool:
    arrays = (command.joint_positions, command.joint_velocities, command.joint_accelerations, command.joint_torques)
    return all(np.all(np.isfinite(a)) for a in arrays)


def test_non_finite_state_holds_the_last_good_command(make_controller, standing_state, rest_targets) -> None:
    controller = make_controller()
    targets = rest_targets(controller, standing_state, 0.0)
    good = controller.step(standing_state, targets)
    bad_state = dataclasses.replace(standing_state, joint_velocities=np.full(24, np.nan))
    held = controller.step(bad_state, targets)
    assert held.fallback_active and "non-finite" in held.fallback_reason
    assert _finite(held)
    np.testing.assert_array_equal(held.joint_positions, good.joint_positions)
    np.testing.assert_array_equal(held.joint_velocities, 0.0)
    assert controller.failed_solves == 0  # bad input is not a failed solve


def test_bad_targets_are_rejected_with_the_reason(make_controller, standing_state, rest_targets) -> None:
    controller = make_controller()
    targets = rest_targets(controller, standing_state, 0.0)
    targets.end_effector.position = np.array([np.inf, 0.0, 1.0])
    assert "non-finite" in controller.step(standing_state, targets).fallback_reason
    targets = rest_targets(controller, standing_state, 150.0)
    assert "payload_mass" in controller.step(standing_state, targets).fallback_reason
    targets = rest_targets(controller, standing_state, 0.0, swing=(0, 1, 2, 3))
    assert "fewer than three stance feet" in controller.step(standing_state, targets).fallback_reason
    wrong = RobotState(
        standing_state.base_position,
        standing_state.base_orientation,
        np.zeros(3),
        np.zeros(3),
        np.zeros(23),
        np.zeros(24),
    )
    command = controller.step(wrong, targets)
    assert "expected 24 joints" in command.fallback_reason and _finite(command)


def test_infeasible_physics_is_a_failed_solve_and_holds(make_controller, standing_state, rest_targets) -> None:
    """Normal forces forced above what the weight can balance: level 1 has no solution."""
    controller = make_controller(normal_force_min=1.0e5, normal_force_max=2.0e5)
    command = controller.step(standing_state, rest_targets(controller, standing_state, 0.0))
    assert command.fallback_active and "level" in command.fallback_reason
    assert controller.failed_solves == 1
    assert _finite(command)
    np.testing.assert_array_equal(command.joint_positions, standing_state.joint_positions)  # measured posture held


def test_construction_leaves_no_command_behind(make_controller, standing_state, rest_targets) -> None:
    """The warm-up cycle in the constructor is not a command: nothing to hold yet, and the
    first cycle integrates from the measured joint state, as if it had not run."""
    controller = make_controller()
    state = dataclasses.replace(
        standing_state,
        joint_positions=standing_state.joint_positions + 0.01,
        joint_velocities=np.full(24, 0.02),
    )
    np.testing.assert_array_equal(controller.hold(state, "no command yet").joint_positions, state.joint_positions)
    command = controller.step(state, rest_targets(controller, state, 0.0))
    assert not command.fallback_active
    dt, q, v, a = controller.config.period, state.joint_positions, state.joint_velocities, command.joint_accelerations
    low, high = controller.joint_lower, controller.joint_upper
    expected_q, expected_v = np.clip(q + v * dt + 0.5 * dt * dt * a, low, high), v + a * dt
    # ... with the stance legs then made consistent (test_desired_state checks that step).
    layout = controller._layout(tuple(range(6)))
    args = (layout.contact_jacobian, layout.stance_joints, layout.stance_columns)
    assert project_stance_legs(expected_q, q, *args, low, high)
    assert project_stance_legs(expected_v, np.zeros(24), *args, np.full(24, -np.inf), np.full(24, np.inf))
    np.testing.assert_allclose(command.joint_positions, expected_q, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(command.joint_velocities, expected_v, rtol=0.0, atol=1e-12)


def test_orientations_are_checked(make_controller, standing_state, rest_targets) -> None:
    """A non-unit quaternion and non-orthonormal rotations (scaled, sheared) are rejected
    by name; a proper rotation and a unit quaternion off the axes pass."""
    controller = make_controller()
    tilted = dataclasses.replace(standing_state, base_orientation=np.array([0.0, 0.0, 0.0, 1.002]))
    assert "not a unit quaternion" in controller.step(tilted, rest_targets(controller, standing_state)).fallback_reason
    turned = dataclasses.replace(standing_state, base_orientation=np.array([0.0, 0.0, np.sin(0.05), np.cos(0.05)]))
    assert "quaternion" not in controller.step(turned, rest_targets(controller, turned)).fallback_reason
    shear = np.zeros((3, 3))
    shear[0, 2] = 1e-5
    for name, change in (("trunk", lambda r: r * (1.0 + 2e-6)), ("end_effector", lambda r: r + shear)):
        targets = rest_targets(controller, standing_state)
        target = getattr(targets, name)
        rotation = pin.rpy.rpyToMatrix(0.1, -0.2, 0.3)
        target.rotation = rotation
        assert "orthonormal" not in controller.step(standing_state, targets).fallback_reason
        target.rotation = change(rotation)
        reason = controller.step(standing_state, targets).fallback_reason
        assert reason == f"targets.{name}: rotation is not orthonormal"


def test_wbc_status_mode_says_what_the_command_is(make_controller, standing_state, rest_targets) -> None:
    """CONTROLLING for a solution, HOLDING for bad input (with the limit on a plausibility
    rejection), FALLBACK for a failed solve, as WbcStatus.mode's constants."""
    from curtainbot_msgs.msg import WbcStatus
    from curtainbot_wbc import conversions
    from curtainbot_wbc.exceptions import SolverError

    controller = make_controller()
    legs = tuple(leg.name for leg in controller.robot.legs)
    targets = rest_targets(controller, standing_state)

    def status(command) -> WbcStatus:
        return conversions.wbc_status(command, legs, controller.config.levels, {}, 0.4, 0, WbcStatus().header.stamp)

    assert status(controller.step(standing_state, targets)).mode == WbcStatus.MODE_CONTROLLING
    far = rest_targets(controller, standing_state)
    far.end_effector.position = far.end_effector.position + np.array([0.0, 0.0, 0.5])
    held = status(controller.step(standing_state, far))
    assert held.mode == WbcStatus.MODE_HOLDING and held.fallback_active
    assert "end_effector_position" in held.fallback_reason
    bad = rest_targets(controller, standing_state)
    bad.trunk.position = np.full(3, np.nan)
    assert status(controller.step(standing_state, bad)).mode == WbcStatus.MODE_HOLDING

    def failing(*args, **kwargs):
        raise SolverError("forced failure", 2, "forced")

    controller.solver.solve = failing
    failed = status(controller.step(standing_state, targets))
    assert failed.mode == WbcStatus.MODE_FALLBACK and failed.fallback_active
