"""The simulated machine: MuJoCo's rigid-body physics driven by the simulated motion controller.

The actuator layer is `curtainbot_hydraulics.SimulatedMotionController` (the other side of
the driver's CAN protocol, with the servo-valve and chamber-pressure model) with MuJoCo as
its plant: every physics step the plant measures each cylinder's extension and rod
velocity from MuJoCo's joints through the cylinder geometry (`CylinderSet`: law of
cosines, dL/dq), the controller runs its loops for one step, and the piston forces go to
the joints as torques tau_j = sum_c dL_c/dq_j F_c. Frames in, frames out, no bus
and no ROS: the node moves them (sim_node.py).

At t = 0 the robot stands on its feet with the chamber pressures that hold it (static
equilibrium with the least-norm contact forces), so that nothing sags while the driver
enables; the panel waits on its rack (a weld) until the suction catches it.

The panel follows the controller's vacuum gripper (`controller.gripper`), after every
`advance`: with the valve on and the cup within the capture distance / 5 deg of the panel's
back face the cup catches it (weld `suction`, `panel_present`); the rack lets it go once the
vacuum reaches the controller's hold threshold. The cup lets go when the vacuum falls below
the vacuum that holds the panel's weight (quasi-static: clamping p A minus the normal pull,
shear within friction x clamping; `slip_vacuum`) - a slip, the panel falls, unless the rack
or the mount carries it; with the valve vented it is the release. The mount's clips engage
(weld `mount`) when the held panel has been within `panel.mount_engage_distance` /
`mount_engage_angle` of its mark (the clips' play) for `panel.mount_engage_time`, while the
suction still holds: they carry its weight (the mount takes the load before the release), and
when the cup lets go they hold it at its mark (weld `mount`).

The IMU samples on the physics time grid, every `steps_per_sample` physics steps (200 Hz:
every 5th 1 ms step): MuJoCo's `gyro` and `accelerometer` of the step's forward pass (the
state at the step's start time, which stamps the sample) through `ImuModel`'s errors, into
`imu_samples` for the node to publish (`take_imu_samples`).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from curtainbot_hydraulics.bus_layout import BusLayout
from curtainbot_hydraulics.codec import Codec
from curtainbot_hydraulics.servo_valve_model import ServoParameters
from curtainbot_hydraulics.simulated_controller import ControllerTiming, Frame, SimulatedMotionController
from curtainbot_model.config import RobotConfig
from curtainbot_model.cylinder_set import CylinderSet
from curtainbot_sim.imu_model import ImuModel
from curtainbot_sim.machine_errors import MachineErrors, draw_machine_errors
from curtainbot_sim.scene import InitialState, Mount, Scene, build_scene, nominal_robot_spec, weld_here
from curtainbot_sim.sim_config import SimConfig

CAPTURE_ANGLE = math.radians(5.0)  # [rad] the cup catches / the clips engage within this of the mark


CLIP_STIFFNESS = 2e6  # [N/m] the mount's clips: 0.5 mm under the 100 kg panel's weight
CLIP_DAMPING = 2e4  # [N s/m] about 0.7 of critical with the panel's 100 kg


IMU_BACKLOG = 1000  # samples kept for the node (5 s at 200 Hz): a machine run without ROS stays bounded


@dataclass(frozen=True)
class ImuSample:
    """One IMU measurement in the IMU's axes, at sim time `time` (the physics state it saw)."""

    time: float  # [s]
    angular_velocity: np.ndarray  # [rad/s]
    linear_acceleration: np.ndarray  # [m/s^2] specific force (at rest: +9.81 up)


@dataclass(frozen=True)
class Pose:
    position: np.ndarray  # [m] in odom
    quaternion: np.ndarray  # (w, x, y, z), MuJoCo's order


def yaw_quaternion(yaw: float) -> np.ndarray:
    return np.array([math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw)])


class MujocoPlant:
    """MuJoCo as the controller's mechanical plant (the `RodPlant` interface): rod extensions
    and velocities measured through the cylinder geometry, piston forces applied as joint
    torques. The cylinders are mounted with the machine's joint zero offsets (a transducer
    length means the nominal angle plus the offset), and the extensions are read with the
    transducers' noise."""

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        scene: Scene,
        cylinders: CylinderSet,
        errors: MachineErrors | None = None,
        seed: int = 0,
    ) -> None:
        self.model, self.data = model, data
        self.cylinders = cylinders
        self._qpos, self._dof = scene.joint_qpos, scene.joint_dof
        self._joint_of_cylinder = cylinders.joint_index
        self._joint_count = len(cylinders.joint_names)
        errors = errors or MachineErrors.none(self._joint_count)
        self._zero_offset = errors.joint_zero_offset
        self._noise = errors.transducer_noise
        self._rng = np.random.default_rng(seed)
        self.after_step: Callable[[float], None] | None = None  # called with the step's start time
        self.measure()

    def measure(self) -> None:
        lengths, self.arms = self.cylinders.lengths_and_moment_arms(self.data.qpos[self._qpos] + self._zero_offset)
        self.extension = lengths - self.cylinders.retracted_length
        if self._noise > 0.0:
            self.extension = self.extension + self._noise * self._rng.standard_normal(len(lengths))
        self.velocity = self.arms * self.data.qvel[self._dof][self._joint_of_cylinder]

    def step(self, force: np.ndarray, dt: float) -> None:
        """One MuJoCo step (dt is the model's timestep) with piston forces `force` [N]."""
        torques = np.bincount(self._joint_of_cylinder, self.arms * force, self._joint_count)
        self.data.qfrc_applied[self._dof] = torques
        start = self.data.time
        mujoco.mj_step(self.model, self.data)
        if self.after_step is not None:
            self.after_step(start)  # sensordata: the forward pass at `start`
        self.measure()


class SimulatedMachine:
    """The robot in MuJoCo with its 30 cylinders behind the simulated motion controller."""

    def __init__(
        self,
        robot: RobotConfig,
        sim: SimConfig,
        codec: Codec,
        layout: BusLayout,
        initial: InitialState,
        *,
        with_panel: bool = True,
        mount: Mount | None = None,
        feedback_rate: float = 200.0,
    ) -> None:
        self.robot = robot
        self.sim = sim
        self.cylinders = CylinderSet(robot)
        _, start_arms = self.cylinders.lengths_and_moment_arms(np.asarray(initial.joint_positions, dtype=float))
        self.errors = draw_machine_errors(
            sim.machine_errors, nominal_robot_spec(robot), robot.joint_names, self.cylinders.joint_index, start_arms
        )
        self.scene: Scene = build_scene(robot, sim, with_panel=with_panel, mount=mount, errors=self.errors)
        self.model = self.scene.model
        self.data = mujoco.MjData(self.model)
        self.mount = mount
        self._joint_of_cylinder = self.cylinders.joint_index
        self._joint_count = len(robot.joint_names)
        self._qpos = self.scene.joint_qpos
        self._dof = self.scene.joint_dof
        self._panel_offset = np.asarray(robot.payload_com_in_ee, dtype=float)
        self.events: list[str] = []  # what happened to the panel, for the node to log ("t=...: ...")
        self._clipped = False  # the mount's clips carry the panel (while the cup still holds it)
        self._clip_anchor = np.zeros(3)  # [m] where the clips caught the panel's centre of mass
        self._at_mark_for = 0.0  # [s] the held panel within the mount's engage distance / angle of its mark
        self._set_initial_state(initial)
        self.plant = MujocoPlant(
            self.model, self.data, self.scene, self.cylinders, self.errors, seed=sim.machine_errors.seed + 1
        )
        self.imu = ImuModel(sim.imu)
        self.imu_steps_per_sample = round(1.0 / (sim.imu.rate * sim.physics.timestep))
        self.imu_samples: deque[ImuSample] = deque(maxlen=IMU_BACKLOG)
        self._physics_steps = 0
        self.plant.after_step = self._sample_imu
        holding = self._static_cylinder_forces(self.plant.arms)
        servo = ServoParameters(
            valve_bandwidth=sim.servo.valve_bandwidth,
            position_gain=sim.servo.position_gain,
            deadband=sim.servo.deadband,
            force_gain=sim.servo.force_gain,
        )
        timing = ControllerTiming(feedback_rate=feedback_rate, physics_step=sim.physics.timestep)
        self.controller = SimulatedMotionController(
            robot,
            codec,
            layout,
            self.plant.extension,
            plant=self.plant,
            timing=timing,
            servo=servo,
            load_force=holding,
        )

    # Set-up --------------------------------------------------------------------------------
    def _set_initial_state(self, initial: InitialState) -> None:
        qpos = self.data.qpos
        qpos[0:3] = initial.base_position
        qpos[3:7] = yaw_quaternion(initial.base_yaw)
        qpos[self._qpos] = initial.joint_positions
        mujoco.mj_forward(self.model, self.data)
        if self.scene.has_panel:
            ee = self.ee_pose()
            rotation = self.data.xmat[self.scene.ee_body].reshape(3, 3)
            a = self.scene.panel_qpos
            qpos[a : a + 3] = ee.position + rotation @ self._panel_offset
            qpos[a + 3 : a + 7] = ee.quaternion
            mujoco.mj_forward(self.model, self.data)
            weld_here(self.model, self.data, self.scene.equality["rack"])

    def _foot_jacobians(self) -> np.ndarray:
        """Translational Jacobians (6 x 3 x nv) at the feet's ground contact points."""
        radius = self.robot.legs[0].foot_radius
        jacobians = np.zeros((len(self.scene.foot_bodies), 3, self.model.nv))
        for k, body in enumerate(self.scene.foot_bodies):
            point = self.data.xpos[body] - np.array([0.0, 0.0, radius])
            mujoco.mj_jac(self.model, self.data, jacobians[k], None, point, body)
        return jacobians

    def _static_cylinder_forces(self, arms: np.ndarray) -> np.ndarray:
        """Cylinder forces [N] that hold the start pose: base rows balanced by the least-norm
        foot forces, joint torques from the rest, each joint's torque shared by its cylinders
        in proportion to their moment arms (least norm)."""
        mujoco.mj_forward(self.model, self.data)
        gravity = self.data.qfrc_bias.copy()  # at zero velocity: gravity only
        jacobians = self._foot_jacobians()
        stacked = jacobians.reshape(-1, self.model.nv)  # (18, nv)
        forces = np.linalg.lstsq(stacked[:, :6].T, gravity[:6], rcond=None)[0]
        torques = gravity[self._dof] - stacked[:, self._dof].T @ forces
        share = np.bincount(self._joint_of_cylinder, arms * arms, self._joint_count)
        return arms * (torques / share)[self._joint_of_cylinder]

    # Measurements --------------------------------------------------------------------------
    @property
    def time(self) -> float:
        return float(self.data.time)

    @property
    def joint_positions(self) -> np.ndarray:
        return self.data.qpos[self._qpos].copy()

    @property
    def joint_velocities(self) -> np.ndarray:
        return self.data.qvel[self._dof].copy()

    def _pose(self, body: int) -> Pose:
        return Pose(self.data.xpos[body].copy(), self.data.xquat[body].copy())

    def base_pose(self) -> Pose:
        return self._pose(self.scene.base_body)

    def base_rotation(self) -> np.ndarray:
        """odom <- base_link."""
        return self.data.xmat[self.scene.base_body].reshape(3, 3).copy()

    def base_twist(self) -> tuple[np.ndarray, np.ndarray]:
        """Linear and angular velocity of base_link in base_link (nav_msgs/Odometry's child frame)."""
        rotation = self.data.xmat[self.scene.base_body].reshape(3, 3)
        return rotation.T @ self.data.qvel[0:3], self.data.qvel[3:6].copy()

    def ee_pose(self) -> Pose:
        return self._pose(self.scene.ee_body)

    def ee_rotation(self) -> np.ndarray:
        """odom <- ee_link."""
        return self.data.xmat[self.scene.ee_body].reshape(3, 3).copy()

    def panel_pose(self) -> Pose | None:
        return self._pose(self.scene.panel_body) if self.scene.has_panel else None

    def foot_positions(self) -> np.ndarray:
        """leg<i>_foot centres [m] in odom (6 x 3)."""
        return self.data.xpos[self.scene.foot_bodies].copy()

    def foot_orientations(self) -> np.ndarray:
        """leg<i>_foot orientations (6 x 4, w x y z): a rolling foot sphere moves its centre
        without slipping, so slip is judged at the material point that touched down."""
        return self.data.xquat[self.scene.foot_bodies].copy()

    def foot_contact_forces(self) -> np.ndarray:
        """Normal contact force [N] on each foot (sum over its contacts)."""
        forces = np.zeros(len(self.scene.foot_bodies))
        body_of_geom = self.model.geom_bodyid
        wrench = np.zeros(6)
        for i in range(self.data.ncon):
            contact = self.data.contact[i]
            for k, body in enumerate(self.scene.foot_bodies):
                if body_of_geom[contact.geom1] == body or body_of_geom[contact.geom2] == body:
                    mujoco.mj_contactForce(self.model, self.data, i, wrench)
                    forces[k] += wrench[0]
        return forces

    # IMU -----------------------------------------------------------------------------------
    def _sample_imu(self, start: float) -> None:
        """After each physics step: every steps_per_sample-th step's sensors become a sample."""
        step = self._physics_steps
        self._physics_steps += 1
        if step % self.imu_steps_per_sample:
            return
        sensors = self.data.sensordata
        gyro, accel = self.imu.measure(sensors[self.scene.gyro], sensors[self.scene.accelerometer])
        self.imu_samples.append(ImuSample(start, gyro, accel))

    def take_imu_samples(self) -> list[ImuSample]:
        """The samples since the last call, oldest first."""
        if not self.imu_samples:
            return []
        samples = list(self.imu_samples)
        self.imu_samples.clear()
        return samples

    # Panel holders -------------------------------------------------------------------------
    def _panel_error(self, position: np.ndarray, rotation: np.ndarray) -> tuple[float, float]:
        """Position [m] / angle [rad] of the panel from where it sits when held at (position, rotation)."""
        panel = self.panel_pose()
        expected = position + rotation @ self._panel_offset
        panel_rotation = np.zeros(9)
        mujoco.mju_quat2Mat(panel_rotation, panel.quaternion)
        relative = rotation.T @ panel_rotation.reshape(3, 3)
        angle = math.acos(max(-1.0, min(1.0, 0.5 * (np.trace(relative) - 1.0))))
        return float(np.linalg.norm(panel.position - expected)), angle

    @property
    def suction(self) -> bool:
        """The gripper's valve connects the cup to the vacuum supply."""
        return self.controller.gripper is not None and self.controller.gripper.suction_on

    def holders(self) -> tuple[str, ...]:
        """What holds the panel now (ground truth): a subset of rack, suction, mount; () when free."""
        if not self.scene.has_panel:
            return ()
        welds = [name for name, eq in self.scene.equality.items() if self.data.eq_active[eq]]
        return tuple([*welds, "mount"] if self._clipped else welds)

    def slip_vacuum(self) -> float:
        """The vacuum [Pa] below which the cup no longer holds the panel's weight where it is.

        The cup's normal is ee_link's x (the panel lies along +x): gravity's component along it
        pulls the panel off (N), the rest shears (S). The cup holds while the clamping force
        p A - N is positive and S <= mu (p A - N): p_slip = (N + S / mu) / A (0 when the panel
        rests on the cup)."""
        panel = self.sim.panel
        rotation = self.data.xmat[self.scene.ee_body].reshape(3, 3)
        weight = rotation.T @ np.array([0.0, 0.0, -panel.mass * self.robot.gravity])
        pull, shear = weight[0], math.hypot(weight[1], weight[2])
        return max(0.0, (pull + shear / panel.cup_friction) / panel.cup_area)

    def _event(self, text: str) -> None:
        self.events.append(f"t={self.time:.2f} s: {text}")

    def _update_panel(self, dt: float) -> None:
        """The welds follow the gripper and the mount's clips (see the module's docstring)."""
        gripper = self.controller.gripper
        if not self.scene.has_panel or gripper is None:
            return
        eq, active = self.scene.equality, self.data.eq_active
        capture = self.sim.panel.capture_distance
        if not active[eq["suction"]]:
            if self._clipped:
                self._set_clips(True)  # the cup let go: the clips alone hold the panel at its mark
            if gripper.suction_on:
                ee = self.ee_pose()
                distance, angle = self._panel_error(ee.position, self.data.xmat[self.scene.ee_body].reshape(3, 3))
                if distance <= capture and angle <= CAPTURE_ANGLE:
                    weld_here(self.model, self.data, eq["suction"])
                    active[eq["suction"]] = 1
                    gripper.panel_present = True
                    self._event("panel on the cup")
            return
        supported = bool(active[eq["rack"]] or self._clipped)
        slip = self.slip_vacuum()
        # Vented below the hold threshold onto a support, the cup lets go even of a panel that
        # rests on it (ceiling: slip 0), as the gripper then reports it no longer holds.
        vented = not gripper.suction_on and supported and gripper.vacuum < gripper.p.hold_threshold
        if vented or (gripper.vacuum < slip and (not gripper.suction_on or not supported)):
            active[eq["suction"]] = 0
            gripper.panel_present = False
            self._at_mark_for = 0.0
            if supported:
                self._event(f"panel released onto its {'mount' if self._clipped else 'rack'}")
            elif gripper.suction_on:
                self._event(
                    f"panel slipped off the cup at {gripper.vacuum / 1e3:.1f} kPa (holds above "
                    f"{slip / 1e3:.1f} kPa): it falls"
                )
            else:
                self._event("panel released away from any mount: it falls")
            return
        if active[eq["rack"]] and gripper.vacuum >= gripper.p.hold_threshold:
            active[eq["rack"]] = 0
            self._event(f"panel picked at {gripper.vacuum / 1e3:.1f} kPa")
        if self.mount is None:
            return
        panel = self.sim.panel
        distance, angle = self._panel_error(self.mount.position, self.mount.rotation)
        if self._clipped:
            pulled_out = distance > 3.0 * panel.mount_engage_distance
            self._set_clips(not pulled_out)
            if pulled_out:
                self._event(f"panel pulled out of its clips ({distance * 1000:.1f} mm from its mark)")
            return
        at_mark = distance <= panel.mount_engage_distance and angle <= panel.mount_engage_angle
        self._at_mark_for = self._at_mark_for + dt if at_mark else 0.0
        if self._at_mark_for >= panel.mount_engage_time:
            self._set_clips(True)
            self._event(
                f"panel clipped into its mount {distance * 1000:.1f} mm / {math.degrees(angle):.2f} deg "
                "from its mark: the clips carry its weight (the suction still holds)"
            )

    def _set_clips(self, engaged: bool) -> None:
        """The clips hold the panel where they caught it, as a stiff spring-damper on its centre of
        mass (CLIP_STIFFNESS, CLIP_DAMPING), not a weld: a weld would close a rigid loop world -
        panel - cup - arm, which MuJoCo could not integrate on the ceiling and floor tasks (the
        simulation blew up). The spring takes whatever load the arm lets go of."""
        body = self.scene.panel_body
        if engaged and not self._clipped:
            self._clip_anchor = self.data.xipos[body].copy()
        self._clipped = engaged
        if not engaged:
            self.data.xfrc_applied[body, :3] = 0.0
            return
        velocity = np.zeros(6)
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_BODY, body, velocity, 0)
        force = CLIP_STIFFNESS * (self._clip_anchor - self.data.xipos[body]) - CLIP_DAMPING * velocity[3:]
        limit = 2.0 * self.sim.panel.mass * self.robot.gravity
        norm = float(np.linalg.norm(force))
        self.data.xfrc_applied[body, :3] = force if norm <= limit else force * (limit / norm)

    # Stepping ------------------------------------------------------------------------------
    def receive_frames(self, frames: list[Frame]) -> None:
        self.controller.receive_frames(frames)

    def advance(self, dt: float) -> list[Frame]:
        """Run controller and physics for dt [s] (whole physics steps); return the frames sent."""
        frames = self.controller.advance(dt)
        self._update_panel(dt)
        return frames
