"""Closed loop without ROS: the WBC's torques drive Pinocchio's constrained dynamics (an
independent KKT solve with the six feet's ground contacts as rigid point contacts); the end-effector
converges on a target 5 cm away while the trunk bobs 2 cm up and down (a motion the arm's
pitch joints compensate)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from wbc_references import contact_point_model

from curtainbot_wbc.dynamics import RobotState

DT = 0.002  # [s] the WBC's default period
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def _contact_dynamics(model, data, q, v, tau, feet) -> np.ndarray:
    """Accelerations of rigid point contacts: [M -J'; J 0][a; f] = [tau - h; -Jdot v - k J v]."""
    pin.computeAllTerms(model, data, q, v)
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    pin.updateFramePlacements(model, data)
    mass = np.triu(data.M) + np.triu(data.M, 1).T
    jacobian = np.vstack([pin.getFrameJacobian(model, data, f, LWA)[:3] for f in feet])
    drift = np.concatenate([pin.getFrameClassicalAcceleration(model, data, f, LWA).linear for f in feet])
    k = jacobian.shape[0]
    kkt = np.block([[mass, -jacobian.T], [jacobian, np.zeros((k, k))]])
    rhs = np.concatenate((tau - data.nle, -drift - 20.0 * jacobian @ v))
    return np.linalg.solve(kkt, rhs)[: model.nv]


@pytest.mark.timeout(120)
def test_end_effector_converges_while_the_trunk_moves(make_controller, standing_state, rest_targets) -> None:
    controller = make_controller()
    dyn = controller.dynamics
    targets = rest_targets(controller, standing_state, 0.0)
    goal = targets.end_effector.position + np.array([0.05, 0.0, 0.03])
    start_trunk = targets.trunk.position.copy()
    q, v = (x.copy() for x in dyn.configuration(standing_state))
    model, data, contacts = contact_point_model(dyn, q)  # the spheres' material contact points
    tau = np.zeros(model.nv)
    ee_errors, trunk_errors = [], []
    steps = 1500
    for step in range(steps):
        t = step * DT
        phase = 2.0 * math.pi * 0.5 * t
        targets.trunk.position = start_trunk + np.array([0.0, 0.0, 0.02 * math.sin(phase)])
        targets.trunk.linear_velocity = np.array([0.0, 0.0, 0.02 * math.pi * math.cos(phase)])
        targets.trunk.linear_acceleration = np.array([0.0, 0.0, -0.02 * math.pi**2 * math.sin(phase)])
        targets.end_effector.position = goal
        state = RobotState(
            q[:3].copy(), q[3:7].copy(), v[:3].copy(), v[3:6].copy(), q[dyn.q_index].copy(), v[dyn.v_index].copy()
        )
        command = controller.step(state, targets)
        assert not command.fallback_active, command.fallback_reason
        tau[:] = 0.0
        tau[dyn.v_index] = command.joint_torques
        acceleration = _contact_dynamics(model, data, q, v, tau, contacts)
        v = v + acceleration * DT
        q = pin.integrate(model, q, v * DT)
        pin.framesForwardKinematics(model, data, q)
        ee_errors.append(np.linalg.norm(data.oMf[dyn.ee_frame].translation - goal))
        trunk_errors.append(np.linalg.norm(data.oMf[dyn.base_frame].translation - targets.trunk.position))
    assert ee_errors[0] > 0.05
    assert max(ee_errors[-250:]) < 2e-3  # converged to the millimetre in the last 0.5 s
    assert max(trunk_errors[-500:]) < 5e-3  # the trunk follows its moving target meanwhile
