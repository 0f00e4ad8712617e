"""Strict priorities: a lower level never changes a higher level's optimum; the cascade
matches an independent lexicographic reference; unreachable targets saturate."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import qpsolvers

from curtainbot_wbc.hierarchical_qp import HierarchicalQp, PhysicalConstraints, TaskLevel
from curtainbot_wbc.plausibility import PlausibilityLimits
from curtainbot_wbc.qp_backends import INFINITY, PRIMAL_TOLERANCE, make_backend

TRIPOD_SWING = (1, 3, 5)  # leg2, leg4, leg6 swing; leg1, leg3, leg5 stand


@pytest.fixture
def make_controller(make_controller):
    """These tests ask for unreachable targets on purpose: the plausibility limits are open."""
    return lambda **overrides: make_controller(**{"plausibility": PlausibilityLimits.unlimited(), **overrides})


def _conflicting_targets(controller, state, rest_targets):
    targets = rest_targets(controller, state, 100.0, TRIPOD_SWING)
    targets.end_effector.position = targets.end_effector.position + np.array([0.30, 0.10, -0.20])
    targets.trunk.position = targets.trunk.position + np.array([-0.05, 0.04, 0.03])
    targets.feet[1].position = targets.feet[1].position + np.array([0.0, 0.0, 0.15])
    return targets


def _error(command, name: str) -> tuple[float, float]:
    error = next(e for e in command.task_errors if e.name == name)
    return error.linear, error.angular


def test_lower_levels_never_change_the_end_effector_optimum(make_controller, standing_state, rest_targets) -> None:
    full = make_controller()
    command = full.step(standing_state, _conflicting_targets(full, standing_state, rest_targets))
    assert not command.fallback_active, command.fallback_reason
    assert command.levels[0].slack_norm > 1.0  # the targets really conflict: level 2 is saturated
    # Same problem with the lower tasks pushed to the bottom: level 2's optimum is the same.
    alone = make_controller(levels=(("end_effector",), ("trunk", "swing_feet", "posture", "torque", "contact_forces")))
    reference = alone.step(standing_state, _conflicting_targets(alone, standing_state, rest_targets))
    assert command.levels[0].slack_norm == pytest.approx(reference.levels[0].slack_norm, rel=1e-6, abs=1e-6)
    assert _error(command, "end_effector") == pytest.approx(_error(reference, "end_effector"))


def test_swapping_priorities_changes_who_wins(make_controller, standing_state, rest_targets) -> None:
    """With the trunk above the end-effector, the trunk's slack shrinks and the ee's grows."""
    ee_first = make_controller()
    trunk_first = make_controller(
        levels=(("trunk", "swing_feet"), ("end_effector",), ("posture", "torque", "contact_forces"))
    )
    a = ee_first.step(standing_state, _conflicting_targets(ee_first, standing_state, rest_targets))
    b = trunk_first.step(standing_state, _conflicting_targets(trunk_first, standing_state, rest_targets))
    ee_slack_a, trunk_slack_a = a.levels[0].slack_norm, a.levels[1].slack_norm
    trunk_slack_b, ee_slack_b = b.levels[0].slack_norm, b.levels[1].slack_norm
    assert trunk_slack_b <= trunk_slack_a + 1e-9 and ee_slack_a <= ee_slack_b + 1e-9
    assert (trunk_slack_a - trunk_slack_b) + (ee_slack_b - ee_slack_a) > 1e-3


def _reference_lexicographic(constraints: PhysicalConstraints, levels: list[TaskLevel]) -> list[float]:
    """Level-by-level QPs in the full space with proxqp (an augmented-Lagrangian solver),
    each higher optimum held as an equality on the task value: a different formulation
    and a different algorithm from the null-space cascade on daqp under test."""
    rows, lower, upper = constraints.inequalities, constraints.lower, constraints.upper
    inequality = np.vstack((rows[upper < INFINITY], -rows[lower > -INFINITY]))
    bound = np.concatenate((upper[upper < INFINITY], -lower[lower > -INFINITY]))
    eq_matrix, eq_vector = constraints.equalities, constraints.equality_targets
    slacks = []
    n = rows.shape[1]
    for level in levels:
        hessian = level.matrix.T @ level.matrix + 1e-6 * np.eye(n)
        x = qpsolvers.solve_qp(
            hessian,
            -level.matrix.T @ level.vector,
            inequality,
            bound,
            eq_matrix,
            eq_vector,
            solver="proxqp",
            eps_abs=1e-9,
            eps_rel=0.0,
        )
        assert x is not None
        slacks.append(float(np.linalg.norm(level.matrix @ x - level.vector)))
        # Hold the level's achieved values; keep an orthonormal basis of the held rows so
        # that the solver never sees dependent equalities (x satisfies all of them).
        _, singular, vt = np.linalg.svd(np.vstack((eq_matrix, level.matrix)))
        eq_matrix = vt[: int(np.sum(singular > 1e-8 * singular[0]))]
        eq_vector = eq_matrix @ x
    return slacks


def test_cascade_matches_an_independent_lexicographic_reference(make_controller, standing_state, rest_targets) -> None:
    controller = make_controller()
    targets = _conflicting_targets(controller, standing_state, rest_targets)
    captured = {}
    solve = controller.solver.solve

    def capture(constraints, levels):
        captured["problem"] = (dataclasses.replace(constraints), [dataclasses.replace(lv) for lv in levels])
        return solve(constraints, levels)

    controller.solver.solve = capture
    command = controller.step(standing_state, targets)
    constraints, levels = captured["problem"]
    reference = _reference_lexicographic(constraints, levels)
    ours = [level.slack_norm for level in command.levels]
    # Strict priority: ours is optimal level by level, so each level matches the reference
    # once the levels above match (relative to the level's own scale).
    for mine, theirs in zip(ours, reference):
        assert mine == pytest.approx(theirs, rel=1e-4, abs=1e-5)


def test_unreachable_end_effector_target_saturates_gracefully(make_controller, standing_state, rest_targets) -> None:
    controller = make_controller()
    targets = rest_targets(controller, standing_state, 100.0)
    targets.end_effector.position = targets.end_effector.position + np.array([5.0, 0.0, 3.0])
    command = controller.step(standing_state, targets)
    assert not command.fallback_active, command.fallback_reason
    assert command.levels[0].slack_norm > 10.0
    low, high = controller.cylinders.torque_limits(standing_state.joint_positions)
    assert np.all(np.isfinite(command.joint_torques))
    # Held to the solver's tolerance (PRIMAL_TOLERANCE on each row, plus as much slack on the bounds).
    tolerance = 2.0 * PRIMAL_TOLERANCE + 1e-9
    assert np.all(command.joint_torques >= low - tolerance) and np.all(command.joint_torques <= high + tolerance)


def test_other_backends_agree(make_controller, standing_state, rest_targets) -> None:
    """Through qpsolvers, another solver reaches the same hierarchy (same slacks)."""
    daqp = make_controller()
    quadprog = make_controller(backend="qpsolvers:quadprog")
    a = daqp.step(standing_state, _conflicting_targets(daqp, standing_state, rest_targets))
    b = quadprog.step(standing_state, _conflicting_targets(quadprog, standing_state, rest_targets))
    assert not b.fallback_active, b.fallback_reason
    for x, y in zip(a.levels, b.levels):
        assert x.slack_norm == pytest.approx(y.slack_norm, rel=1e-4, abs=1e-5)


def test_backend_names_are_checked() -> None:
    from curtainbot_wbc.exceptions import SolverError

    with pytest.raises(SolverError, match="unknown QP backend"):
        make_backend("gurobi")
    with pytest.raises(SolverError, match="not installed"):
        make_backend("qpsolvers:nonexistent")
    assert HierarchicalQp(make_backend("daqp"), 1e-9).backend.name == "daqp"
