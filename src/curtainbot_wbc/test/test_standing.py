"""Standing on six feet and in a tripod, with and without the 100 kg panel: the solution is
physically consistent against Pinocchio's inverse dynamics (rnea) and Newton's law, and
stays inside the friction pyramids and the cylinder-derived torque limits."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pinocchio as pin
import pytest
from wbc_references import contact_point_model

TRIPOD_SWING = (1, 3, 5)  # leg2, leg4, leg6 swing; leg1, leg3, leg5 stand


def _check_physics(controller, state, command, payload: float) -> None:
    dyn = controller.dynamics
    q, v = dyn.configuration(state)
    vdot = np.zeros(dyn.nv)
    vdot[:6] = command.base_acceleration
    vdot[dyn.v_index] = command.joint_accelerations
    # Inverse dynamics with the solved contact forces applied where the spheres touch the
    # ground: rnea - sum J' f = [0 (base); tau].
    model, data, contacts = contact_point_model(dyn, q)
    generalized = pin.rnea(model, data, q, v, vdot)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    for leg, force in command.contact_forces.items():
        jacobian = pin.getFrameJacobian(model, data, contacts[leg], pin.LOCAL_WORLD_ALIGNED)[:3]
        generalized -= jacobian.T @ force
        if not v.any():  # at rest the contact points' accelerations are J vdot: zero in stance
            np.testing.assert_allclose(jacobian @ vdot, 0.0, atol=1e-9)
    scale = (controller.robot.total_mass() + payload) * controller.robot.gravity
    np.testing.assert_allclose(generalized[:6], 0.0, atol=1e-6 * scale)
    np.testing.assert_allclose(generalized[dyn.v_index], command.joint_torques, atol=1e-6 * scale)
    # Newton: the ground forces carry the weight and accelerate the centre of mass.
    pin.centerOfMass(model, data, q, v, vdot)
    total = sum(command.contact_forces.values())
    mass = controller.robot.total_mass() + payload
    np.testing.assert_allclose(
        total, mass * (data.acom[0] + [0.0, 0.0, controller.robot.gravity]), rtol=1e-6, atol=1e-3
    )
    # Friction pyramid (inscribed: mu / sqrt(2) per axis) and normal-force bounds.
    mu = controller.config.friction_coefficient / math.sqrt(2.0)
    for force in command.contact_forces.values():
        assert controller.config.normal_force_min - 1e-6 <= force[2] <= controller.config.normal_force_max + 1e-6
        assert abs(force[0]) <= mu * force[2] + 1e-6 and abs(force[1]) <= mu * force[2] + 1e-6
    low, high = controller.cylinders.torque_limits(state.joint_positions)
    assert np.all(command.joint_torques >= low - 1e-6) and np.all(command.joint_torques <= high + 1e-6)


@pytest.mark.parametrize("payload", [0.0, 100.0])
def test_six_feet_carry_the_weight(make_controller, standing_state, rest_targets, payload: float) -> None:
    controller = make_controller()
    command = controller.step(standing_state, rest_targets(controller, standing_state, payload))
    assert not command.fallback_active, command.fallback_reason
    assert all(level.solved for level in command.levels)
    total = sum(command.contact_forces.values())
    weight = (controller.robot.total_mass() + payload) * controller.robot.gravity
    assert total[2] == pytest.approx(weight, rel=1e-3)  # at rest the centre of mass barely moves
    _check_physics(controller, standing_state, command, payload)
    assert command.support_margin > 0.5


@pytest.mark.parametrize("payload", [0.0, 100.0])
def test_tripod_is_solved(make_controller, standing_state, rest_targets, payload: float) -> None:
    controller = make_controller()
    command = controller.step(standing_state, rest_targets(controller, standing_state, payload, TRIPOD_SWING))
    assert not command.fallback_active, command.fallback_reason
    assert sorted(command.contact_forces) == [0, 2, 4]
    _check_physics(controller, standing_state, command, payload)
    assert command.support_margin > 0.0


def test_contact_switch_between_cycles_is_clean(make_controller, standing_state, rest_targets) -> None:
    """Six feet, then a tripod, then six feet again on consecutive cycles: each is solved,
    the lifted feet carry nothing, and the torques stay bounded."""
    controller = make_controller()
    commands = []
    for swing in ((), TRIPOD_SWING, (), TRIPOD_SWING):
        command = controller.step(standing_state, rest_targets(controller, standing_state, 100.0, swing))
        assert not command.fallback_active, command.fallback_reason
        _check_physics(controller, standing_state, command, 100.0)
        commands.append(command)
    assert sorted(commands[1].contact_forces) == [0, 2, 4] and sorted(commands[2].contact_forces) == list(range(6))
    low, high = controller.cylinders.torque_limits(standing_state.joint_positions)
    for before, after in itertools.pairwise(commands):
        assert np.all(np.abs(after.joint_torques - before.joint_torques) <= (high - low))
