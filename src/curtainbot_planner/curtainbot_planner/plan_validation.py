"""Check a whole-body plan at every sample before it is commanded.

At each sample: at least three stance feet; every foot within its leg's reach and joint
limits (closed-form leg IK); the end-effector target within the arm's workspace (arm IK
with the trunk at its planned pose, warm-started from the previous sample); and the
whole-body centre of mass (Pinocchio, panel included while the suction holds it) inside
the stance feet's support polygon by the stability margin.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from curtainbot_model.exceptions import ModelError
from curtainbot_model.support_polygon import support_margin
from curtainbot_planner.exceptions import UnreachableGoalError, UnstablePlanError
from curtainbot_planner.target_sampling import PlanSample, WholeBodyPlan, sample_times
from curtainbot_planner.whole_body_model import WholeBodyModel


@dataclass
class PlanReport:
    samples: int = 0
    min_stability_margin: float = np.inf  # [m]
    min_stance_count: int = 6
    max_arm_position_error: float = 0.0  # [m]
    max_arm_orientation_error: float = 0.0  # [rad]
    min_arm_limit_margin: float = np.inf  # [rad]
    times: list[float] = field(default_factory=list)
    arm_joint_positions: list[np.ndarray] = field(default_factory=list)
    margins: list[float] = field(default_factory=list)


def check_sample(
    sample: PlanSample,
    model: WholeBodyModel,
    margin: float,
    arm_initial: np.ndarray | None,
    holds_in_world: bool,
    hint: np.ndarray | None = None,
) -> tuple[float, np.ndarray, float, float, float]:
    """Stability margin [m], arm joints [rad] and arm IK errors of one sample; raises on a violation."""
    t = sample.t
    if sample.stance_count < 3:
        raise UnstablePlanError(f"only {sample.stance_count} feet in stance", t)
    trunk_p, trunk_r = sample.trunk.position, sample.trunk.rotation
    feet = np.array([f.position for f in sample.feet])
    try:
        leg_q = model.leg_joint_positions(trunk_p, trunk_r, feet)
    except ModelError as error:
        raise UnreachableGoalError(f"foot out of reach: {error}", t) from error
    ee = sample.end_effector
    if holds_in_world:
        if hint is not None:  # a joint-space transfer: its own joints are the best start
            arm_initial = hint
        result = model.solve_arm_ik(trunk_p, trunk_r, ee.position, ee.rotation, arm_initial)
        if not result.converged:
            raise UnreachableGoalError(
                f"ee_link target outside the arm's workspace in phase {ee.phase!r}: remaining error "
                f"{result.position_error * 1000:.1f} mm, {np.degrees(result.orientation_error):.2f} deg",
                t,
            )
        arm_q, errors = result.joint_positions, (result.position_error, result.orientation_error, result.limit_margin)
    else:
        arm_q = model.carry_joint_positions
        errors = (0.0, 0.0, float(np.min(np.minimum(arm_q - model.arm_lower, model.arm_upper - arm_q))))
    payload = ee.payload_mass if ee.suction_on else 0.0
    com = model.center_of_mass(trunk_p, trunk_r, leg_q, arm_q, payload)
    stance_xy = np.array([f.position[:2] for f in sample.feet if f.in_contact])
    value = support_margin(com[:2], stance_xy)
    if value < margin:
        raise UnstablePlanError(
            f"centre of mass {value:.3f} m inside the support polygon, below the {margin:.3f} m margin "
            f"({sample.stance_count} stance feet, phase {ee.phase!r})",
            t,
        )
    return value, arm_q, *errors


def validate_plan(
    plan: WholeBodyPlan,
    model: WholeBodyModel,
    margin: float,
    rate: float,
    arm_initial: np.ndarray | None = None,
    keep_samples: bool = False,
) -> PlanReport:
    """Check every sample of `plan` at `rate` [Hz]; raise UnreachableGoalError or
    UnstablePlanError at the first violation, else return the plan's worst figures."""
    report = PlanReport()
    arm_q = arm_initial
    for t in sample_times(plan.t0, plan.t_end, rate):
        sample = plan.sample(float(t))
        hint = None
        if plan.holds_end_effector_in_world:
            segment = plan.end_effector.phase_at(float(t)).segment
            hint = segment.joint_hint(float(t)) if hasattr(segment, "joint_hint") else None
        value, arm_q, position_error, orientation_error, limit_margin = check_sample(
            sample, model, margin, arm_q, plan.holds_end_effector_in_world, hint
        )
        report.samples += 1
        report.min_stability_margin = min(report.min_stability_margin, value)
        report.min_stance_count = min(report.min_stance_count, sample.stance_count)
        report.max_arm_position_error = max(report.max_arm_position_error, position_error)
        report.max_arm_orientation_error = max(report.max_arm_orientation_error, orientation_error)
        report.min_arm_limit_margin = min(report.min_arm_limit_margin, limit_margin)
        if keep_samples:
            report.times.append(float(t))
            report.arm_joint_positions.append(np.array(arm_q))
            report.margins.append(value)
    return report
