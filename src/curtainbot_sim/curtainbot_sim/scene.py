"""The MuJoCo scene: the robot from the same generated URDF as Pinocchio's, on a floor,
with the panel as a free body and the installation fixtures.

The robot is the URDF that `curtainbot_model.urdf_generator` builds from config/robot.yaml
(so dimensions, inertias and joint ranges are the controller's), compiled by MuJoCo with
static links kept (leg<i>_foot, ee_link stay bodies) and a free joint on base_link. Added
here: the floor (flat, rough height field or one step), the panel (a free box with the
WBC's plate mass), two weld constraints that move the panel between holders - `rack`
(where it waits to be picked, active at start) and `suction` (ee_link, following the
controller's vacuum gripper); the mount's clips are a spring in machine.py - and the mount
surface of the task: a wall, a ceiling or a floor slab `fixture_gap` beyond the panel's
face at its mark. Collision groups: robot geoms (1) touch the floor; the panel (2)
touches the floor and the fixtures, never the robot.

The IMU: site `imu` on base_link at the mounting of config/sim.yaml `imu.position` /
`imu.rpy` (imu_link in base_link), with MuJoCo's sensors `gyro` (the site's angular
velocity in its own axes [rad/s]) and `accelerometer` (its specific force in its own axes
[m/s^2]: the linear acceleration minus gravity, a - g with g = (0, 0, -9.81) in odom, so
a robot at rest reads +9.81 along the IMU's axis that points up - what a real accelerometer
and sensor_msgs/Imu (REP 145) report). MuJoCo computes both in the forward pass of mj_step,
i.e. for the state before the step's integration.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import mujoco
import numpy as np

from curtainbot_model.config import RobotConfig
from curtainbot_model.urdf_generator import build_urdf
from curtainbot_sim.exceptions import SceneError
from curtainbot_sim.imu_model import imu_mounting
from curtainbot_sim.machine_errors import MachineErrors, apply_to_spec
from curtainbot_sim.sim_config import SimConfig

ROBOT_GROUP, PANEL_GROUP = 1, 2
FLOOR_SIZE = 30.0  # [m] half extent of the floor


class MountKind(enum.IntEnum):
    """Where a panel goes; the values are InstallPanel.Goal's task constants."""

    WALL = 0
    CEILING = 1
    FLOOR = 2


@dataclass(frozen=True)
class Mount:
    """The panel's mark: ee_link's pose at release in odom (as the InstallPanel goal gives it)."""

    kind: MountKind
    position: np.ndarray
    rotation: np.ndarray


@dataclass(frozen=True)
class InitialState:
    """The machine at t = 0: base_link pose in odom and the joint positions (robot order)."""

    base_position: np.ndarray
    base_yaw: float
    joint_positions: np.ndarray


@dataclass
class Scene:
    """A compiled model and the indices the machine needs (robot joint order throughout)."""

    model: mujoco.MjModel
    joint_qpos: np.ndarray  # qpos address of each robot joint
    joint_dof: np.ndarray  # dof address of each robot joint
    base_body: int
    ee_body: int
    foot_bodies: np.ndarray
    imu_site: int
    gyro: slice  # the `gyro` sensor's 3 values in data.sensordata
    accelerometer: slice  # the `accelerometer` sensor's 3 values in data.sensordata
    panel_body: int = -1
    panel_qpos: int = -1
    equality: dict[str, int] = field(default_factory=dict)  # rack, suction

    @property
    def has_panel(self) -> bool:
        return self.panel_body >= 0


def nominal_robot_spec(robot: RobotConfig) -> mujoco.MjSpec:
    """The robot as the controller's model has it (the generated URDF), not yet compiled."""
    return mujoco.MjSpec.from_string(build_urdf(robot))


def _robot_spec(robot: RobotConfig, sim: SimConfig, errors: MachineErrors | None) -> mujoco.MjSpec:
    spec = nominal_robot_spec(robot)
    spec.compiler.fusestatic = False  # keep leg<i>_foot and ee_link as bodies
    spec.compiler.discardvisual = True
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE  # the URDF's inertials only
    spec.option.timestep = sim.physics.timestep
    spec.option.integrator = {
        "euler": mujoco.mjtIntegrator.mjINT_EULER,
        "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
        "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
        "rk4": mujoco.mjtIntegrator.mjINT_RK4,
    }[sim.physics.integrator]
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.noslip_iterations = sim.physics.noslip_iterations
    spec.body("base_link").add_freejoint(name="base_link")
    position, rotation = imu_mounting(sim.imu)
    spec.body("base_link").add_site(name="imu", pos=position.tolist(), quat=_quat(rotation).tolist())
    for name, kind in (
        ("gyro", mujoco.mjtSensor.mjSENS_GYRO),
        ("accelerometer", mujoco.mjtSensor.mjSENS_ACCELEROMETER),
    ):
        spec.add_sensor(name=name, type=kind, objtype=mujoco.mjtObj.mjOBJ_SITE, objname="imu")
    for joint in robot.joint_names:
        spec.joint(joint).damping = [sim.physics.joint_damping, 0.0, 0.0]  # linear term only
        spec.joint(joint).armature = sim.physics.joint_armature
    if errors is not None:
        apply_to_spec(errors, spec, robot.joint_names)
    for geom in spec.geoms:
        geom.contype, geom.conaffinity = ROBOT_GROUP, ROBOT_GROUP
        geom.friction = [sim.physics.ground_friction, 0.005, 0.0001]
        geom.solref = list(sim.physics.contact_solref)
    return spec


def _add_floor(spec: mujoco.MjSpec, sim: SimConfig) -> None:
    floor = sim.floor
    common = {
        "contype": ROBOT_GROUP | PANEL_GROUP,
        "conaffinity": ROBOT_GROUP | PANEL_GROUP,
        "friction": [sim.physics.ground_friction, 0.005, 0.0001],
        "solref": list(sim.physics.contact_solref),
    }
    if floor.kind == "rough":
        cells = round(2 * FLOOR_SIZE / floor.rough_cell) + 1
        heights = np.random.default_rng(floor.seed).uniform(0.0, 1.0, cells * cells)
        heights[[0, 1]] = 0.0, 1.0  # the full amplitude is used
        spec.add_hfield(
            name="rough_floor",
            size=[FLOOR_SIZE, FLOOR_SIZE, floor.rough_amplitude, 0.1],
            nrow=cells,
            ncol=cells,
            userdata=heights.tolist(),
        )
        spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname="rough_floor", **common)
        return
    spec.worldbody.add_geom(
        name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[FLOOR_SIZE, FLOOR_SIZE, 0.1], **common
    )
    if floor.kind == "stepped":
        half_x = 0.5 * FLOOR_SIZE
        spec.worldbody.add_geom(
            name="step",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[half_x, FLOOR_SIZE, 0.5 * floor.step_height],
            pos=[floor.step_x + half_x, 0.0, 0.5 * floor.step_height],
            **common,
        )


def _quat(rotation: np.ndarray) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rotation, dtype=float).reshape(9))
    return quat


def _add_panel(spec: mujoco.MjSpec, robot: RobotConfig, sim: SimConfig, mount: Mount | None) -> None:
    thickness, width, height = sim.panel.size
    mass = sim.panel.mass
    panel = spec.worldbody.add_body(
        name="panel",
        mass=mass,
        inertia=[
            mass / 12.0 * (width**2 + height**2),
            mass / 12.0 * (thickness**2 + height**2),
            mass / 12.0 * (thickness**2 + width**2),
        ],
        explicitinertial=True,
    )
    panel.add_freejoint(name="panel")
    panel.add_geom(
        name="panel",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[0.5 * thickness, 0.5 * width, 0.5 * height],
        contype=PANEL_GROUP,
        conaffinity=PANEL_GROUP,
        friction=[0.5, 0.005, 0.0001],
    )
    for name, body1, body2, active in (
        ("rack", "panel", "world", True),
        ("suction", "ee_link", "panel", False),
    ):
        spec.add_equality(
            name=name,
            type=mujoco.mjtEq.mjEQ_WELD,
            objtype=mujoco.mjtObj.mjOBJ_BODY,
            name1=body1,
            name2=body2,
            active=active,
            solref=[0.002, 1.0],  # stiff: the panel may not sag on its holder (2 physics steps)
            solimp=[0.99, 0.999, 0.001, 0.5, 2.0],
        )
    if mount is not None:
        # The mount surface: a slab fixture_gap beyond the panel's far face at its mark.
        x_axis = mount.rotation[:, 0]
        depth = 0.1
        offset = robot.payload_com_in_ee[0] + 0.5 * thickness + sim.panel.fixture_gap + 0.5 * depth
        spec.worldbody.add_geom(
            name=f"{mount.kind.name.lower()}_fixture",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.5 * depth, 2.0, 2.0],
            pos=(np.asarray(mount.position) + offset * x_axis).tolist(),
            quat=_quat(mount.rotation).tolist(),
            contype=PANEL_GROUP,
            conaffinity=PANEL_GROUP,
        )


def build_scene(
    robot: RobotConfig,
    sim: SimConfig,
    *,
    with_panel: bool = True,
    mount: Mount | None = None,
    errors: MachineErrors | None = None,
) -> Scene:
    """Compile the scene (the nominal robot, or the one with `errors`); the panel's holders
    are placed by `place_panel` once the start pose is set."""
    if mount is not None and not with_panel:
        raise SceneError("a mount fixture needs the panel")
    spec = _robot_spec(robot, sim, errors)
    _add_floor(spec, sim)
    if with_panel:
        _add_panel(spec, robot, sim, mount)
    model = spec.compile()

    def joint(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)

    def body(name: str) -> int:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)

    scene = Scene(
        model=model,
        joint_qpos=np.array([model.jnt_qposadr[joint(n)] for n in robot.joint_names]),
        joint_dof=np.array([model.jnt_dofadr[joint(n)] for n in robot.joint_names]),
        base_body=body("base_link"),
        ee_body=body("ee_link"),
        foot_bodies=np.array([body(leg.foot_frame) for leg in robot.legs]),
        imu_site=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "imu"),
        gyro=_sensor_values(model, "gyro"),
        accelerometer=_sensor_values(model, "accelerometer"),
    )
    if with_panel:
        scene.panel_body = body("panel")
        scene.panel_qpos = int(model.jnt_qposadr[joint("panel")])
        scene.equality = {
            name: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_EQUALITY, name) for name in ("rack", "suction")
        }
    return scene


def _sensor_values(model: mujoco.MjModel, name: str) -> slice:
    sensor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)
    address = int(model.sensor_adr[sensor])
    return slice(address, address + int(model.sensor_dim[sensor]))


def weld_here(model: mujoco.MjModel, data: mujoco.MjData, equality: int) -> None:
    """Set a weld's relative pose to the bodies' current one, so that switching it on moves nothing."""
    body1, body2 = model.eq_obj1id[equality], model.eq_obj2id[equality]
    weld_at(model, equality, data.xpos[body1], data.xquat[body1], data.xpos[body2], data.xquat[body2])


def weld_at(
    model: mujoco.MjModel, equality: int, x1: np.ndarray, q1: np.ndarray, x2: np.ndarray, q2: np.ndarray
) -> None:
    """Set a weld's relative pose to the one of body1 at (x1, q1) and body2 at (x2, q2) (quaternions w x y z).

    MuJoCo's weld error is (x1 + R1 relpos) - (x2 + R2 anchor) and the axis of
    q1^-1 q2 relquat (with the anchor at body2's origin)."""
    r1 = np.zeros(9)
    mujoco.mju_quat2Mat(r1, np.asarray(q1, dtype=float))
    relquat = np.zeros(4)
    q2_inverse = np.zeros(4)
    mujoco.mju_negQuat(q2_inverse, np.asarray(q2, dtype=float))
    mujoco.mju_mulQuat(relquat, q2_inverse, np.asarray(q1, dtype=float))
    model.eq_data[equality, 0:3] = 0.0
    model.eq_data[equality, 3:6] = r1.reshape(3, 3).T @ (np.asarray(x2, dtype=float) - np.asarray(x1, dtype=float))
    model.eq_data[equality, 6:10] = relquat
    model.eq_data[equality, 10] = 1.0
