"""The MuJoCo scene is the controller's robot: masses, inertias, limits and kinematics against
Pinocchio on the same generated URDF; floors, fixtures and collision groups as documented."""

from __future__ import annotations

import itertools

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from curtainbot_model.urdf_generator import build_urdf
from curtainbot_sim.exceptions import SceneError
from curtainbot_sim.scene import PANEL_GROUP, ROBOT_GROUP, MountKind, build_scene


@pytest.fixture(scope="module")
def pinocchio_model(robot):
    return pin.buildModelFromXML(build_urdf(robot), pin.JointModelFreeFlyer())


@pytest.fixture(scope="module")
def scene(robot, sim_config):
    return build_scene(robot, sim_config, with_panel=False)


def test_masses_inertias_and_limits_are_the_urdf_ones(robot, scene, pinocchio_model) -> None:
    model = scene.model
    robot_mass = sum(model.body_mass[b] for b in range(1, model.nbody))
    assert robot_mass == pytest.approx(robot.total_mass(), rel=1e-9)
    for name in robot.joint_names:
        joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        assert tuple(model.jnt_range[joint]) == pytest.approx((robot.joint(name).lower, robot.joint(name).upper))
        # The child body's inertia about its COM, as Pinocchio has it (MuJoCo diagonalizes it).
        body = model.jnt_bodyid[joint]
        inertia = pinocchio_model.inertias[pinocchio_model.getJointId(name)]
        assert model.body_mass[body] == pytest.approx(inertia.mass)
        assert np.sort(model.body_inertia[body]) == pytest.approx(np.sort(np.linalg.eigvalsh(inertia.inertia)))


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_forward_kinematics_matches_pinocchio(robot, scene, pinocchio_model, seed: int) -> None:
    rng = np.random.default_rng(seed)
    model, data = scene.model, mujoco.MjData(scene.model)
    q_joints = np.array([rng.uniform(j.lower, j.upper) for j in robot.joints])
    position, quaternion_xyzw = rng.uniform(-1, 1, 3), rng.normal(size=4)
    quaternion_xyzw /= np.linalg.norm(quaternion_xyzw)
    data.qpos[0:3] = position
    data.qpos[3:7] = quaternion_xyzw[[3, 0, 1, 2]]  # MuJoCo: w first
    data.qpos[scene.joint_qpos] = q_joints
    mujoco.mj_kinematics(model, data)
    q = pin.neutral(pinocchio_model)
    q[0:3], q[3:7] = position, quaternion_xyzw
    for name, value in zip(robot.joint_names, q_joints, strict=True):
        q[pinocchio_model.joints[pinocchio_model.getJointId(name)].idx_q] = value
    pin_data = pinocchio_model.createData()
    pin.framesForwardKinematics(pinocchio_model, pin_data, q)
    for body, frame in [(scene.ee_body, "ee_link"), (scene.base_body, "base_link")] + [
        (b, leg.foot_frame) for b, leg in zip(scene.foot_bodies, robot.legs, strict=True)
    ]:
        placement = pin_data.oMf[pinocchio_model.getFrameId(frame)]
        assert data.xpos[body] == pytest.approx(placement.translation, abs=1e-9)
        assert data.xmat[body].reshape(3, 3) == pytest.approx(placement.rotation, abs=1e-9)


def _collides(model: mujoco.MjModel, a: int, b: int) -> bool:
    return bool(model.geom_contype[a] & model.geom_conaffinity[b] or model.geom_contype[b] & model.geom_conaffinity[a])


def test_panel_touches_floor_and_fixture_never_the_robot(robot, sim_config) -> None:
    target = np.array([2.5, 0.0, 1.6])
    scene = build_scene(robot, sim_config, mount=_wall(target))
    model = scene.model
    panel = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "panel")
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    fixture = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "wall_fixture")
    robot_geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] not in (0, scene.panel_body)]
    assert robot_geoms and all(model.geom_contype[g] == ROBOT_GROUP for g in robot_geoms)
    assert not any(_collides(model, panel, g) for g in robot_geoms)
    assert not any(_collides(model, fixture, g) for g in robot_geoms)
    assert _collides(model, panel, floor) and _collides(model, panel, fixture)
    assert all(_collides(model, floor, g) for g in robot_geoms)
    assert model.geom_contype[panel] == PANEL_GROUP
    # The wall's face lies fixture_gap beyond the panel's far face at its mark (along x).
    far_face = target[0] + robot.payload_com_in_ee[0] + 0.5 * sim_config.panel.size[0]
    face = model.geom_pos[fixture][0] - model.geom_size[fixture][0]
    assert face - far_face == pytest.approx(sim_config.panel.fixture_gap, abs=1e-12)


def _wall(target):
    from curtainbot_sim.scene import Mount

    return Mount(MountKind.WALL, target, pin.rpy.rpyToMatrix(0.0, 0.0, 0.0))


@pytest.mark.parametrize("kind", ["flat", "rough", "stepped"])
def test_floors(robot, sim_config, kind: str) -> None:
    scene = build_scene(robot, sim_config.with_floor(kind), with_panel=False)
    model = scene.model
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    if kind == "rough":
        assert model.geom_type[floor] == mujoco.mjtGeom.mjGEOM_HFIELD
        heights = model.hfield_data * model.hfield_size[0][2]
        assert heights.max() - heights.min() == pytest.approx(sim_config.floor.rough_amplitude, rel=0.05)
    else:
        assert model.geom_type[floor] == mujoco.mjtGeom.mjGEOM_PLANE
    step = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "step")
    assert (step >= 0) == (kind == "stepped")
    if kind == "stepped":
        top = model.geom_pos[step][2] + model.geom_size[step][2]
        edge = model.geom_pos[step][0] - model.geom_size[step][0]
        assert (top, edge) == pytest.approx((sim_config.floor.step_height, sim_config.floor.step_x))


def test_bad_scene_requests_are_refused(robot, sim_config) -> None:
    with pytest.raises(SceneError, match="needs the panel"):
        build_scene(robot, sim_config, with_panel=False, mount=_wall(np.zeros(3)))
    from curtainbot_sim.exceptions import SimConfigError

    with pytest.raises(SimConfigError, match=r"floor\.kind"):
        sim_config.with_floor("icy")


def test_every_robot_joint_has_damping_and_armature(robot, scene, sim_config) -> None:
    dofs = scene.joint_dof
    assert scene.model.dof_damping[dofs] == pytest.approx(np.full(len(dofs), sim_config.physics.joint_damping))
    assert scene.model.dof_armature[dofs] == pytest.approx(np.full(len(dofs), sim_config.physics.joint_armature))
    assert not set(itertools.chain(dofs)) & set(range(6))  # the free base is not damped
    assert scene.model.dof_damping[:6] == pytest.approx(np.zeros(6))
