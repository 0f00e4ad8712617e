"""The release gate: the payload the arm carries, from its efforts, against Pinocchio; the
gate's decision table."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from curtainbot_model.model_report import build_model_with_payload
from curtainbot_planner.payload_estimate import carried_payload_mass
from curtainbot_planner.planner_config import PlannerConfig
from curtainbot_planner.release_gate import ReleaseEvidence, release_refusal
from curtainbot_planner.rotations import rotation_from_rpy
from curtainbot_planner.whole_body_model import WholeBodyModel

pytestmark = pytest.mark.timeout(120)


@pytest.fixture(scope="module")
def model(robot) -> WholeBodyModel:
    return WholeBodyModel(robot, PlannerConfig().arm)


def static_arm_efforts(robot, model: WholeBodyModel, rotation: np.ndarray, arm_q: np.ndarray, mass: float):
    """The arm's joint torques holding still with `mass` on ee_link: inverse dynamics (RNEA,
    zero velocity and acceleration) of model_report's model, not the estimator's path."""
    reference = build_model_with_payload(robot, mass)
    data = reference.createData()
    q = pin.neutral(reference)
    q[3:7] = pin.Quaternion(rotation).coeffs()
    for name, value in zip(model.arm_joint_names, arm_q):
        q[reference.joints[reference.getJointId(name)].idx_q] = value
    tau = pin.rnea(reference, data, q, np.zeros(reference.nv), np.zeros(reference.nv))
    return np.array([tau[reference.joints[reference.getJointId(n)].idx_v] for n in model.arm_joint_names])


@settings(max_examples=40, deadline=None)
@given(
    fractions=st.lists(st.floats(0.0, 1.0), min_size=6, max_size=6),
    mass=st.floats(0.0, 100.0),
    roll=st.floats(-0.08, 0.08),
    pitch=st.floats(-0.08, 0.08),
    yaw=st.floats(-math.pi, math.pi),
)
def test_the_efforts_of_a_known_payload_give_its_mass_back(robot, model, fractions, mass, roll, pitch, yaw) -> None:
    arm_q = model.arm_lower + np.array(fractions) * (model.arm_upper - model.arm_lower)
    rotation = rotation_from_rpy(roll, pitch, yaw)
    column = model.arm_gravity_torques(rotation, arm_q, 1.0) - model.arm_gravity_torques(rotation, arm_q, 0.0)
    assume(np.linalg.norm(column) >= 5.0)  # the efforts see the payload (a panel held out, not hanging)
    efforts = static_arm_efforts(robot, model, rotation, arm_q, mass)
    assert carried_payload_mass(model, rotation, arm_q, efforts) == pytest.approx(mass, abs=1e-6)


def test_the_carry_pose_sees_the_mount_taking_the_load(robot, model) -> None:
    """Half the panel on the mount: the efforts of 50 kg say 50 kg; a noisy effort (5 N m on
    every joint) moves the estimate by a few kilograms only."""
    rotation, q = np.eye(3), model.carry_joint_positions
    efforts = static_arm_efforts(robot, model, rotation, q, 50.0)
    assert carried_payload_mass(model, rotation, q, efforts) == pytest.approx(50.0, abs=1e-6)
    noisy = carried_payload_mass(model, rotation, q, efforts + 5.0)
    assert abs(noisy - 50.0) < 5.0


GOOD = ReleaseEvidence("", 0.001, 0.002, 10.0, 100.0)


@pytest.mark.parametrize(
    ("evidence", "refusal"),
    [
        (GOOD, ""),
        (ReleaseEvidence("", 0.003, 0.0087, 30.0, 100.0), ""),  # every bound met exactly
        (ReleaseEvidence("driver FAULT, not active", 0.001, 0.002, 10.0, 100.0), "not following: driver FAULT"),
        (ReleaseEvidence("WBC HOLDING", 0.001, 0.002, 10.0, 100.0), "not following: WBC HOLDING"),
        (ReleaseEvidence("", 0.0035, 0.002, 10.0, 100.0), "ee_link 3.5 mm"),
        (ReleaseEvidence("", 0.001, 0.01, 10.0, 100.0), "0.57 deg from the mark"),
        (ReleaseEvidence("", math.inf, math.inf, 10.0, 100.0), "no measured ee_link pose"),
        (ReleaseEvidence("", 0.001, 0.002, 30.5, 100.0), "still carries 30 kg of 100 kg"),
        (
            ReleaseEvidence("", 0.001, 0.002, 92.0, 100.0),
            "the arm still carries 92 kg of 100 kg: the mount has not taken the panel",
        ),
        (ReleaseEvidence("", 0.001, 0.002, None, 100.0), "no arm joint efforts"),
        (ReleaseEvidence("", 0.001, 0.002, None, 0.0), ""),  # no panel: nothing for the mount to take
    ],
)
def test_the_gate_grants_only_when_every_condition_holds(evidence, refusal) -> None:
    result = release_refusal(evidence, 0.003, 0.0087, 0.3)
    if refusal:
        assert refusal in result
    else:
        assert result == ""


def test_a_failed_machine_check_comes_first() -> None:
    """Several conditions failing: the machine is named (the others cannot be trusted then)."""
    result = release_refusal(ReleaseEvidence("wbc_status stale", 0.1, 0.1, 100.0, 100.0), 0.003, 0.0087, 0.3)
    assert result.startswith("the machine is not following: wbc_status stale")
