"""MuJoCo's IMU sensors against the machine's own state: site `imu` sits at the configured
mounting on base_link, the gyro is the base's angular velocity (qvel) in the IMU's axes, and
the accelerometer is the specific force a - g in the IMU's axes - the gravity reaction
R_imu^T (0, 0, 9.81) for a robot at rest - with a and R_imu from qpos alone."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from curtainbot_sim.imu_model import imu_mounting, rpy_matrix
from curtainbot_sim.scene import build_scene
from curtainbot_sim.sim_config import SimConfig

pytestmark = pytest.mark.timeout(120)

NOISE_OFF = dict.fromkeys(
    [f"{sensor}_{error}" for sensor in ("gyro", "accel") for error in ("noise_density", "bias_instability")]
    + [f"{sensor}_{error}" for sensor in ("gyro", "accel") for error in ("turn_on_bias", "resolution")],
    0.0,
)
MOUNT_RPY = (0.3, -0.2, 1.0)  # [rad] a tilted mounting: every axis of the check is exercised


def _noise_free(sim: SimConfig, rpy: tuple[float, float, float] = MOUNT_RPY) -> SimConfig:
    return dataclasses.replace(sim, imu=dataclasses.replace(sim.imu, rpy=rpy, **NOISE_OFF))


def _rotation(quaternion_wxyz: np.ndarray) -> np.ndarray:
    matrix = np.zeros(9)
    mujoco.mju_quat2Mat(matrix, np.asarray(quaternion_wxyz, dtype=float))
    return matrix.reshape(3, 3)


def test_rpy_is_urdfs_convention() -> None:
    rng = np.random.default_rng(2)
    for _ in range(20):
        rpy = rng.uniform(-np.pi, np.pi, 3)
        assert rpy_matrix(rpy) == pytest.approx(pin.rpy.rpyToMatrix(*rpy), abs=1e-12)


def test_site_and_sensors_are_at_the_configured_mounting(robot, sim_config) -> None:
    sim = _noise_free(sim_config)
    scene = build_scene(robot, sim, with_panel=False)
    model = scene.model
    site = scene.imu_site
    assert mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, site) == "imu"
    assert model.site_bodyid[site] == scene.base_body
    position, rotation = imu_mounting(sim.imu)
    assert model.site_pos[site] == pytest.approx(position, abs=1e-12)
    assert _rotation(model.site_quat[site]) == pytest.approx(rotation, abs=1e-12)
    for name, kind, values in (
        ("gyro", mujoco.mjtSensor.mjSENS_GYRO, scene.gyro),
        ("accelerometer", mujoco.mjtSensor.mjSENS_ACCELEROMETER, scene.accelerometer),
    ):
        sensor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)
        assert model.sensor_type[sensor] == kind and model.sensor_objid[sensor] == site
        assert (values.start, values.stop) == (model.sensor_adr[sensor], model.sensor_adr[sensor] + 3)
    assert model.opt.gravity == pytest.approx([0.0, 0.0, -robot.gravity])


def test_gyro_is_the_base_angular_velocity_in_imu_axes_in_any_state(robot, sim_config) -> None:
    """MuJoCo's free joint angular velocity qvel[3:6] is in base_link's axes; the gyro reads it
    in the IMU's: R_mount^T qvel[3:6], whatever the pose and the joints do."""
    sim = _noise_free(sim_config)
    scene = build_scene(robot, sim, with_panel=False)
    model, data = scene.model, mujoco.MjData(scene.model)
    _, mount = imu_mounting(sim.imu)
    rng = np.random.default_rng(4)
    for _ in range(20):
        data.qpos[0:3] = rng.uniform(-1.0, 1.0, 3) + np.array([0.0, 0.0, 2.0])
        quaternion = rng.normal(size=4)
        data.qpos[3:7] = quaternion / np.linalg.norm(quaternion)
        data.qpos[scene.joint_qpos] = [rng.uniform(j.lower, j.upper) for j in robot.joints]
        data.qvel[:] = rng.normal(size=model.nv)
        mujoco.mj_forward(model, data)
        assert data.sensordata[scene.gyro] == pytest.approx(mount.T @ data.qvel[3:6], abs=1e-12)


def test_standing_machine_imu_reads_its_own_state(robot, sim_config, make_machine) -> None:
    """3 s of the standing machine (noise off), physics step by physics step. Each sample,
    stamped with the state it measured: the gyro is R_mount^T qvel[3:6]; the accelerometer the
    second difference of the site's position (from qpos) minus g, in the IMU's axes, while
    the trunk rocks on its soft contacts; at rest, the gravity reaction R_imu^T (0, 0, 9.81)."""
    sim = _noise_free(sim_config)
    machine = make_machine(sim=sim)
    h = machine.model.opt.timestep
    position, mount = imu_mounting(sim.imu)
    states: dict[float, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}  # time -> site position, R_imu, qvel
    samples = []

    def record() -> None:
        qpos, qvel = machine.data.qpos, machine.data.qvel
        base = _rotation(qpos[3:7])
        states[machine.time] = (qpos[0:3] + base @ position, base @ mount, qvel[3:6].copy())

    record()
    for _ in range(round(3.0 / h)):
        machine.advance(h)  # one physics step
        record()
        samples += machine.take_imu_samples()
    times = sorted(states)
    assert len(samples) == round(3.0 * sim.imu.rate)
    assert [s.time for s in samples] == times[:: machine.imu_steps_per_sample][: len(samples)]
    gravity = np.array([0.0, 0.0, -robot.gravity])
    largest = 0.0
    for sample in samples[1:-1]:
        k = times.index(sample.time)
        (before, _, _), (here, rotation, angular), (after, _, _) = (states[times[i]] for i in (k - 1, k, k + 1))
        assert sample.angular_velocity == pytest.approx(mount.T @ angular, abs=1e-12)
        acceleration = (after - 2.0 * here + before) / h**2
        largest = max(largest, float(np.linalg.norm(acceleration)))
        # The second difference is exact to O(h x jerk): 0.1 m/s^2 (1 % of g) off while the soft
        # contacts take the weight (|a| up to 11 m/s^2 in the first 50 ms), 1e-3 m/s^2 after 0.2 s.
        tolerance = 0.15 if sample.time < 0.2 else 3e-3
        assert sample.linear_acceleration == pytest.approx(rotation.T @ (acceleration - gravity), abs=tolerance)
    assert largest > 1.0  # the touch-down and the rocking tested the dynamic part too
    _, rotation, angular = states[samples[-1].time]
    assert np.linalg.norm(angular) < 1e-3  # at rest
    assert samples[-1].linear_acceleration == pytest.approx(rotation.T @ [0.0, 0.0, robot.gravity], abs=1e-3)
