"""The generated URDF: identical to the committed one, and what Pinocchio loads from it
matches the config (joints, frames, masses, limits, the 3 m installation height)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from model_fixtures import WORKSPACE, full_configuration

from curtainbot_model.config import RobotConfig, load_robot_config
from curtainbot_model.cylinder_set import CylinderSet
from curtainbot_model.leg_kinematics import LegKinematics
from curtainbot_model.urdf_generator import build_urdf

COMMITTED_URDF = WORKSPACE / "src" / "curtainbot_model" / "urdf" / "curtainbot.urdf"


def test_committed_urdf_is_generated_from_the_workspace_config() -> None:
    generated = build_urdf(load_robot_config(WORKSPACE / "config" / "robot.yaml"))
    assert COMMITTED_URDF.read_text() == generated, (
        "URDF out of date: run `generate_urdf config/robot.yaml -o src/curtainbot_model/urdf/curtainbot.urdf`"
    )


def test_generation_is_deterministic(config: RobotConfig) -> None:
    assert build_urdf(config) == build_urdf(config)


def test_installed_urdf_is_the_committed_one(urdf_path: Path) -> None:
    assert urdf_path.read_text() == COMMITTED_URDF.read_text()


def test_pinocchio_model_dimensions(pin_model: pin.Model, config: RobotConfig) -> None:
    assert pin_model.nq == 31 and pin_model.nv == 30
    assert set(pin_model.names[2:]) == set(config.joint_names)
    frames = {f.name for f in pin_model.frames}
    assert {"base_link", "ee_link"} | {f"leg{i}_foot" for i in range(1, 7)} <= frames


def test_masses_and_limits_match_the_config(pin_model: pin.Model, config: RobotConfig) -> None:
    data = pin_model.createData()
    assert pin.computeTotalMass(pin_model, data) == pytest.approx(config.total_mass(), rel=1e-9)
    for joint in config.joints:
        index = pin_model.joints[pin_model.getJointId(joint.name)].idx_q
        assert pin_model.lowerPositionLimit[index] == pytest.approx(joint.lower)
        assert pin_model.upperPositionLimit[index] == pytest.approx(joint.upper)


def test_urdf_effort_limit_is_available_over_the_whole_range(pin_model: pin.Model, config: RobotConfig) -> None:
    cylinders = CylinderSet(config)
    rng = np.random.default_rng(1)
    lower = np.array([j.lower for j in config.joints])
    upper = np.array([j.upper for j in config.joints])
    efforts = np.array(
        [pin_model.effortLimit[pin_model.joints[pin_model.getJointId(n)].idx_v] for n in config.joint_names]
    )
    for _ in range(200):
        q = rng.uniform(lower, upper)
        tau_low, tau_high = cylinders.torque_limits(q)
        assert np.all(efforts <= -tau_low * (1 + 1e-6)) and np.all(efforts <= tau_high * (1 + 1e-6))


def _standing_configuration(
    pin_model: pin.Model, config: RobotConfig, arm: dict[str, float]
) -> tuple[np.ndarray, float]:
    """Base height at which feet with femur 0.35 rad and tibia -1.9 rad touch z = 0."""
    legs = {}
    for leg in config.legs:
        legs.update(dict(zip(leg.joint_names, (0.0, 0.35, -1.9))))
    foot_z = LegKinematics(config.legs[0]).foot_position_in_base(np.array([0.0, 0.35, -1.9]))[2]
    height = -foot_z + config.legs[0].foot_radius
    q = full_configuration(pin_model, {**legs, **arm})
    q[2] = height
    return q, height


def test_the_arm_reaches_the_paper_installation_height(pin_model: pin.Model, config: RobotConfig) -> None:
    """Standing on the ground, the suction cup reaches 3 m (the paper's installation height)."""
    q, _ = _standing_configuration(pin_model, config, {"arm_2": 1.2, "arm_3": -0.2, "manip_1": 0.2})
    data = pin_model.createData()
    pin.framesForwardKinematics(pin_model, data, q)
    assert data.oMf[pin_model.getFrameId("ee_link")].translation[2] >= 3.0


def test_payload_adds_its_weight_at_the_suction_cup(config: RobotConfig) -> None:
    """The report's payload model: arm_2's gravity torque grows by m g times the panel's
    horizontal lever arm about the arm_2 axis (first principles)."""
    from curtainbot_model.model_report import build_model_with_payload

    mass = 100.0
    loaded, empty = build_model_with_payload(config, mass), build_model_with_payload(config, 0.0)
    assert pin.computeTotalMass(loaded) == pytest.approx(config.total_mass() + mass)
    q = full_configuration(loaded, {"arm_2": 0.6, "arm_3": -0.9, "manip_1": 0.3})
    data = loaded.createData()
    pin.framesForwardKinematics(loaded, data, q)
    ee = data.oMf[loaded.getFrameId("ee_link")]
    panel = ee.act(np.asarray(config.payload_com_in_ee))
    arm_2 = data.oMi[loaded.getJointId("arm_2")].translation
    extra = pin.computeGeneralizedGravity(loaded, loaded.createData(), q) - pin.computeGeneralizedGravity(
        empty, empty.createData(), q
    )
    index = loaded.joints[loaded.getJointId("arm_2")].idx_v
    assert abs(extra[index]) == pytest.approx(mass * config.gravity * (panel[0] - arm_2[0]), rel=1e-9)


@pytest.mark.parametrize(
    ("joint", "rpy"),
    [("manip_1", (0.0, -0.5, 0.0)), ("manip_2", (0.0, 0.0, 0.5)), ("manip_3", (0.5, 0.0, 0.0))],
    ids=["pitch", "yaw", "roll"],
)
def test_the_manipulator_modules_pitch_yaw_and_roll_the_panel(
    pin_model: pin.Model, joint: str, rpy: tuple[float, float, float]
) -> None:
    """From the stretched arm (ee_link along base_link x), 0.5 rad on one module turns
    ee_link as the README's table says: manip_1 raises its x (about -y), manip_2 turns it
    to the left (about z), manip_3 rolls about it (elementary rotations as the reference)."""
    data = pin_model.createData()
    ee = pin_model.getFrameId("ee_link")
    pin.framesForwardKinematics(pin_model, data, full_configuration(pin_model, {}))
    stretched = data.oMf[ee].rotation.copy()
    np.testing.assert_allclose(stretched, np.eye(3), atol=1e-12)
    pin.framesForwardKinematics(pin_model, data, full_configuration(pin_model, {joint: 0.5}))
    np.testing.assert_allclose(data.oMf[ee].rotation, pin.rpy.rpyToMatrix(*rpy), atol=1e-12)


def test_the_wrist_yaw_turns_the_panel_back_against_the_slew(pin_model: pin.Model) -> None:
    """arm_1 slews the arm aside; manip_2 turned by the opposite angle faces the panel
    straight ahead again, off the slew plane (what walking along a facade needs)."""
    data = pin_model.createData()
    pin.framesForwardKinematics(pin_model, data, full_configuration(pin_model, {"arm_1": 0.4, "manip_2": -0.4}))
    placement = data.oMf[pin_model.getFrameId("ee_link")]
    np.testing.assert_allclose(placement.rotation, np.eye(3), atol=1e-12)
    assert placement.translation[1] > 0.3  # to the left of base_link's x axis
