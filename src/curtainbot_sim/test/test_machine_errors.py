"""The machine is not the model: the drawn errors stay within their bounds, are the seed's,
reach the compiled MuJoCo model and the plant's measurements, and put the real ee_link a few
millimetres from where the nominal kinematics (Pinocchio) put it."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from curtainbot_model.cylinder_set import CylinderSet
from curtainbot_model.urdf_generator import build_urdf
from curtainbot_sim.machine_errors import MIN_LINK, MachineErrorsConfig, draw_machine_errors
from curtainbot_sim.scene import build_scene, nominal_robot_spec


def _nominal_ee(robot, base_position: np.ndarray, base_rotation: np.ndarray, q: np.ndarray) -> np.ndarray:
    """ee_link in odom by Pinocchio on the nominal URDF (joints in the robot's order)."""
    model = pin.buildModelFromXML(build_urdf(robot))
    data = model.createData()
    configuration = pin.neutral(model)
    for name, value in zip(robot.joint_names, q, strict=True):
        configuration[model.joints[model.getJointId(name)].idx_q] = value
    pin.framesForwardKinematics(model, data, configuration)
    placement = data.oMf[model.getFrameId("ee_link")]
    return base_position + base_rotation @ placement.translation


def _draw(robot, config: MachineErrorsConfig):
    cylinders = CylinderSet(robot)
    q = np.array([0.5 * (j.lower + j.upper) for j in robot.joints])
    _, arms = cylinders.lengths_and_moment_arms(q)
    return draw_machine_errors(config, nominal_robot_spec(robot), robot.joint_names, cylinders.joint_index, arms), arms


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_the_drawn_errors_stay_within_their_bounds(robot, seed: int) -> None:
    config = MachineErrorsConfig(seed=seed)
    errors, arms = _draw(robot, config)
    assert errors.link_length and max(abs(v) for v in errors.link_length.values()) <= config.link_length
    assert all(1 - config.mass_fraction <= v <= 1 + config.mass_fraction for v in errors.mass.values())
    assert np.linalg.norm(errors.chassis_com) <= config.chassis_com
    assert np.abs(errors.joint_zero_offset).max() <= config.joint_zero_offset
    # Each joint's friction: its cylinders' seals (50-100 % of the bound) through their arms.
    joints = CylinderSet(robot).joint_index
    most = np.bincount(joints, np.abs(arms) * config.cylinder_friction, len(robot.joint_names))
    assert np.all(errors.joint_friction <= most + 1e-9) and np.all(errors.joint_friction >= 0.5 * most - 1e-9)


def test_a_seed_is_one_machine_and_another_seed_another(robot) -> None:
    first, _ = _draw(robot, MachineErrorsConfig(seed=1))
    again, _ = _draw(robot, MachineErrorsConfig(seed=1))
    other, _ = _draw(robot, MachineErrorsConfig(seed=2))
    assert np.array_equal(first.joint_zero_offset, again.joint_zero_offset) and first.link_length == again.link_length
    assert not np.array_equal(first.joint_zero_offset, other.joint_zero_offset)


def test_disabled_is_the_nominal_machine(robot) -> None:
    errors, _ = _draw(robot, MachineErrorsConfig(enabled=False))
    assert not errors.link_length and not errors.mass and not errors.chassis_com.any()
    assert not errors.joint_zero_offset.any() and not errors.joint_friction.any() and errors.transducer_noise == 0.0


def test_the_errors_reach_the_compiled_model(robot, sim_with_errors) -> None:
    sim = sim_with_errors
    errors, _ = _draw(robot, sim.machine_errors)
    nominal = build_scene(robot, sim, with_panel=False).model
    real = build_scene(robot, sim, with_panel=False, errors=errors).model

    def body(model, name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)

    for name, error in errors.link_length.items():
        b = body(nominal, name)
        length = np.linalg.norm(nominal.body_pos[b])
        assert length >= MIN_LINK
        assert np.linalg.norm(real.body_pos[b]) == pytest.approx(length + error, abs=1e-12)
        # Along the link: the direction is the drawing's.
        assert np.cross(real.body_pos[b], nominal.body_pos[b]) == pytest.approx(np.zeros(3), abs=1e-12)
    for name, scale in errors.mass.items():
        b = body(nominal, name)
        assert real.body_mass[b] == pytest.approx(nominal.body_mass[b] * scale)
        assert real.body_inertia[b] == pytest.approx(nominal.body_inertia[b] * scale)
    base = body(nominal, "base_link")
    assert real.body_ipos[base] == pytest.approx(nominal.body_ipos[base] + errors.chassis_com)
    dofs = [real.jnt_dofadr[mujoco.mj_name2id(real, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in robot.joint_names]
    assert real.dof_frictionloss[dofs] == pytest.approx(errors.joint_friction)
    assert not nominal.dof_frictionloss.any()


def test_the_real_ee_link_is_millimetres_from_the_nominal_kinematics(robot, make_machine, sim_with_errors) -> None:
    """At the start pose, Pinocchio's nominal forward kinematics on the joint angles the
    transducers report against MuJoCo's ee_link: the machine's few-mm error, which the docking
    correction must take out."""
    machine = make_machine(sim=sim_with_errors)
    measured_q = machine.joint_positions + machine.errors.joint_zero_offset  # what the transducers say
    nominal_ee = _nominal_ee(robot, machine.base_pose().position, machine.base_rotation(), measured_q)
    error = np.linalg.norm(machine.ee_pose().position - nominal_ee)
    assert 0.5e-3 < error < 0.02
    nominal = make_machine()  # the configured scenarios' machine: the nominal one
    exact = _nominal_ee(robot, nominal.base_pose().position, nominal.base_rotation(), nominal.joint_positions)
    assert np.linalg.norm(nominal.ee_pose().position - exact) < 1e-6  # the nominal machine is the model


def test_the_transducers_report_the_mounted_lengths_with_their_noise(make_machine, sim_with_errors) -> None:
    machine = make_machine(sim=sim_with_errors)
    plant = machine.plant
    q = machine.joint_positions + machine.errors.joint_zero_offset
    exact = machine.cylinders.lengths(q) - machine.cylinders.retracted_length
    readings = []
    for _ in range(400):
        plant.measure()
        readings.append(plant.extension - exact)
    readings = np.array(readings)
    noise = machine.errors.transducer_noise
    assert np.abs(readings.mean(axis=0)).max() < 5 * noise / np.sqrt(400)  # unbiased
    assert readings.std() == pytest.approx(noise, rel=0.05)
