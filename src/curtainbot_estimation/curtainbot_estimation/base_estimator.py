"""The base estimator: IMU samples, joint states and the gait's contact schedule in, the base's
pose and twist in odom out, with covariances and a validity verdict. ROS-free; the node feeds
it messages in their arrival order.

Start-up: the machine stands still for `init_duration` of IMU samples. Their mean specific
force levels the base (roll, pitch) and their mean rate is the gyro's turn-on bias; heading
and the horizontal position are given (odom's origin and heading: the operator's or the
scenario's start pose), the height follows from the feet standing on the ground plane z = 0.
Then every IMU sample propagates the EKF, and every joint state moves the rolling feet,
detects contact and updates the EKF with the stance feet (the state at the latest IMU sample:
at most one IMU period, 5 ms at 200 Hz, between the two).

A foot on a pad and real ground sinks as it takes its load (the simulation's contact: 3 mm
standing on six legs, up to 9 mm on a tripod): anchored at touchdown, that sinking would read
as the base rising, a step at a time. Each foot is measured where its centre would be
unloaded, raised by its vertical support force over `ground_stiffness`; the ground gives more
than that under the first kilonewton, so a foot is anchored and measured only once it has
carried `measure_load` for `settle_time` (a sinking model off by 0.5 mm at the anchoring is
0.5 mm of drift per step). What remains still ratchets the height up a little at each step
(0.2 mm/s in one wall_walking run, none in another): the absolute fix is to bound it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from curtainbot_estimation.base_ekf import THETA, BaseEkf, EkfNoise, FootUpdate
from curtainbot_estimation.contact import ContactDetector, ContactThresholds
from curtainbot_estimation.leg_odometry import LegOdometry
from curtainbot_model.config import RobotConfig


@dataclass(frozen=True)
class EstimatorConfig:
    """config/estimation.yaml."""

    noise: EkfNoise = field(default_factory=EkfNoise)
    contact: ContactThresholds = field(default_factory=ContactThresholds)
    imu_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [rad] IMU axes in base_link
    joint_sigma: float = 1.0e-4  # [rad] a joint angle's noise from its cylinder's transducer
    init_duration: float = 0.2  # [s] of IMU samples standing still before the filter starts
    max_imu_gap: float = 0.05  # [s] a longer gap is not integrated: the state is invalid until re-initialised
    imu_timeout: float = 0.05  # [s] no IMU sample this long: invalid
    joint_timeout: float = 0.05  # [s] no joint state this long: invalid (the IMU alone drifts)
    max_position_sigma: float = 0.05  # [m] beyond: invalid
    max_tilt_sigma: float = 0.02  # [rad] beyond: invalid
    ground_stiffness: float = math.inf  # [N/m] foot pad and ground: a foot's centre sinks F_z / k
    prism: tuple[float, float, float] = (0.0, 0.0, 0.7)  # [m] the total station's prism in base_link
    map_from_odom: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)  # x, y, z [m], yaw [rad] of odom in map
    max_fix_age: float = 0.5  # [s] a fix older than this (at the latest IMU sample) is not used
    measure_load: float = 0.0  # [N] a foot in contact is measured only while it carries this much
    settle_time: float = 0.0  # [s] and once it has carried it this long (a touchdown's transient over)

    def validate(self) -> EstimatorConfig:
        positive = ("joint_sigma", "init_duration", "max_imu_gap", "imu_timeout", "joint_timeout", "ground_stiffness")
        for name in (*positive, "max_fix_age"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"estimation.{name} must be > 0, got {getattr(self, name)}")
        for name in ("measure_load", "settle_time"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"estimation.{name} must be >= 0, got {getattr(self, name)}")
        if not self.noise.initial_tilt < self.max_tilt_sigma:
            raise ValueError(
                f"estimation: noise.initial_tilt ({self.noise.initial_tilt}) must be below max_tilt_sigma "
                f"({self.max_tilt_sigma}), or every start is invalid until the feet are measured"
            )
        self.contact.validate()
        return self


@dataclass(frozen=True)
class BaseEstimate:
    stamp: float  # [s] of the latest IMU sample
    position: np.ndarray  # [m] base_link in odom
    rotation: np.ndarray  # odom <- base_link
    linear_velocity: np.ndarray  # [m/s] in base_link axes (nav_msgs/Odometry's twist frame)
    angular_velocity: np.ndarray  # [rad/s] in base_link axes
    pose_covariance: np.ndarray  # 6x6: position in odom, rotation error in base axes
    twist_covariance: np.ndarray  # 6x6
    in_contact: np.ndarray  # bool (6,): the feet standing (the ones measured are those settled under load)
    valid: bool
    problems: tuple[str, ...]  # why not valid, for diagnostics ("" when valid)


class BaseEstimator:
    def __init__(self, config: EstimatorConfig, robot: RobotConfig, start_xy_yaw=(0.0, 0.0, 0.0)) -> None:
        self.config = config.validate()
        self.legs = LegOdometry(robot)
        self.ekf = BaseEkf(config.noise, len(self.legs.legs))
        self.contact = ContactDetector(config.contact, len(self.legs.legs))
        self.imu_rotation = pin.rpy.rpyToMatrix(*config.imu_rpy)  # base <- imu
        self.start = tuple(float(v) for v in start_xy_yaw)
        self.scheduled_stance: np.ndarray | None = None
        self.initialized = False
        self._init_samples: list[tuple[np.ndarray, np.ndarray]] = []
        self._init_started: float | None = None
        self.last_imu: float | None = None
        self.last_joints: float | None = None
        self.last_feet: np.ndarray | None = None  # (6, 3) base_link, the latest joint state's
        self.last_support = np.zeros(len(self.legs.legs))  # [N] vertical, up: each foot's load, the latest
        self.last_update: FootUpdate | None = None
        self.loaded_since = np.full(len(self.legs.legs), np.inf)  # [s] each foot carrying measure_load since
        self.gap_problem = ""
        self.counts = {
            "imu": 0,
            "joints": 0,
            "imu_gaps": 0,
            "rejected_feet": 0,
            "out_of_order": 0,
            "fixes": 0,
            "rejected_fixes": 0,
            "stale_fixes": 0,
        }
        x, y, z, yaw = config.map_from_odom
        self.odom_in_map = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, yaw), np.array([x, y, z]))
        self.prism = np.array(config.prism, dtype=float)
        self.last_fix_nis = math.nan

    # Inputs --------------------------------------------------------------------------------
    def on_imu(self, stamp: float, gyro: np.ndarray, accel: np.ndarray) -> None:
        """One IMU sample, in the IMU's axes [rad/s], [m/s^2] (specific force)."""
        gyro = self.imu_rotation @ np.asarray(gyro, dtype=float)
        accel = self.imu_rotation @ np.asarray(accel, dtype=float)
        if self.last_imu is not None and stamp <= self.last_imu:
            self.counts["out_of_order"] += 1
            return
        self.counts["imu"] += 1
        previous, self.last_imu = self.last_imu, stamp
        if not self.initialized:
            self._collect(stamp, gyro, accel)
            return
        dt = stamp - previous
        if dt > self.config.max_imu_gap:
            self.counts["imu_gaps"] += 1
            self.gap_problem = f"IMU gap of {dt:.3f} s (max_imu_gap {self.config.max_imu_gap} s): re-initialising"
            self._restart(stamp, gyro, accel)
            return
        self.ekf.propagate(gyro, accel, dt)

    def on_schedule(self, stance: np.ndarray) -> None:
        """The planner's contact schedule (swing_foot_targets' in_contact, leg order)."""
        self.scheduled_stance = np.asarray(stance, dtype=bool)

    def on_joints(self, stamp: float, q: np.ndarray, qd: np.ndarray, effort: np.ndarray) -> FootUpdate | None:
        """A joint state (robot order): rolling feet moved, contact detected, stance feet measured."""
        self.counts["joints"] += 1
        q = np.asarray(q, dtype=float)
        previous, self.last_joints = self.last_joints, stamp
        rotation = self.ekf.rotation if self.initialized else np.eye(3)  # before levelling: within a few deg
        forces = self.legs.support_forces(q, np.asarray(effort, dtype=float)) @ rotation.T  # in odom
        sinking = np.maximum(forces[:, 2], 0.0) / self.config.ground_stiffness
        self.last_feet = self.legs.foot_positions(q) + np.outer(sinking, rotation[2])  # unloaded, base_link
        self.last_support = forces[:, 2].copy()
        in_contact = self.contact.update(forces[:, 2], self.scheduled_stance)
        loaded = in_contact & (forces[:, 2] >= self.config.measure_load)
        self.loaded_since[~loaded] = np.inf
        self.loaded_since[loaded] = np.minimum(self.loaded_since[loaded], stamp)
        settled = stamp - self.loaded_since >= self.config.settle_time
        if not self.initialized:
            return None
        ekf = self.ekf
        if previous is not None and stamp > previous:
            rolling = self.legs.rolling_velocities(q, qd, ekf.rotation, ekf.angular_velocity)
            ekf.move_feet(rolling * (stamp - previous))
        covariances = self.legs.foot_covariances(q, self.config.joint_sigma)
        self.last_update = ekf.update_feet(self.last_feet, covariances, settled)
        self.counts["rejected_feet"] += int(self.last_update.rejected.sum())
        return self.last_update

    def odom_point(self, point_in_map: np.ndarray) -> np.ndarray:
        """A point measured in map (the total station's frame) in odom."""
        return self.odom_in_map.actInv(np.asarray(point_in_map, dtype=float))

    def on_fix(self, stamp: float, point_in_map: np.ndarray) -> bool:
        """The prism on the chassis measured in map by a total station at `stamp` [s] (delivered
        later); whether it was used. Not before start-up, nor when older than max_fix_age."""
        if not self.initialized:
            return False
        age = self.last_imu - stamp
        if age > self.config.max_fix_age:
            self.counts["stale_fixes"] += 1
            return False
        point = self.odom_in_map.actInv(np.asarray(point_in_map, dtype=float))
        self.last_fix_nis, used = self.ekf.update_fix(point, self.prism, max(age, 0.0))
        self.counts["fixes" if used else "rejected_fixes"] += 1
        return used

    # Start-up ------------------------------------------------------------------------------
    def _collect(self, stamp: float, gyro: np.ndarray, accel: np.ndarray) -> None:
        if self._init_started is None:
            self._init_started = stamp
        self._init_samples.append((gyro, accel))
        if stamp - self._init_started >= self.config.init_duration and self.last_feet is not None:
            self._initialize()

    def _restart(self, stamp: float, gyro: np.ndarray, accel: np.ndarray) -> None:
        """After an IMU gap the state is lost: level again from fresh samples, keeping the pose's
        heading and horizontal position as the new start."""
        if self.initialized:
            yaw = math.atan2(self.ekf.rotation[1, 0], self.ekf.rotation[0, 0])
            self.start = (float(self.ekf.position[0]), float(self.ekf.position[1]), yaw)
        self.initialized = False
        self._init_samples = []
        self._init_started = None
        self._collect(stamp, gyro, accel)

    def _initialize(self) -> None:
        gyro = np.mean([g for g, _ in self._init_samples], axis=0)
        accel = np.mean([a for _, a in self._init_samples], axis=0)
        x, y, yaw = self.start
        rotation = pin.rpy.rpyToMatrix(0.0, 0.0, yaw) @ level(accel)
        feet_in_odom = self.last_feet @ rotation.T
        z = float(np.mean(self.legs.foot_radius - feet_in_odom[:, 2]))  # feet on the ground plane z = 0
        self.ekf.initialize(rotation, np.array([x, y, z]))
        self.ekf.gyro_bias = gyro  # standing still: the mean rate is the turn-on bias
        self.initialized = True
        self.gap_problem = ""
        self._init_samples = []

    # Output --------------------------------------------------------------------------------
    def estimate(self, now: float) -> BaseEstimate | None:
        """The state at the latest IMU sample, judged at `now` [s] (None before start-up)."""
        if not self.initialized:
            return None
        ekf, c = self.ekf, self.config
        problems = []
        if self.gap_problem:
            problems.append(self.gap_problem)
        if now - self.last_imu > c.imu_timeout:
            problems.append(f"no IMU sample for {now - self.last_imu:.3f} s (imu_timeout {c.imu_timeout} s)")
        if self.last_joints is None or now - self.last_joints > c.joint_timeout:
            age = math.inf if self.last_joints is None else now - self.last_joints
            problems.append(f"no joint state for {age:.3f} s (joint_timeout {c.joint_timeout} s)")
        position_sigma = math.sqrt(np.linalg.eigvalsh(ekf.covariance[3:6, 3:6]).max())
        if position_sigma > c.max_position_sigma:
            problems.append(f"position sigma {position_sigma:.4f} m > max_position_sigma {c.max_position_sigma} m")
        tilt = ekf.rotation @ ekf.covariance[THETA, THETA] @ ekf.rotation.T  # in odom axes
        tilt_sigma = math.sqrt(np.linalg.eigvalsh(tilt[:2, :2]).max())
        if tilt_sigma > c.max_tilt_sigma:
            problems.append(f"tilt sigma {tilt_sigma:.4f} rad > max_tilt_sigma {c.max_tilt_sigma} rad")
        if not self.contact.in_contact.any():  # measured or not: a touchdown settling still stands
            problems.append("no foot in contact")
        return BaseEstimate(
            stamp=self.last_imu,
            position=ekf.position.copy(),
            rotation=ekf.rotation.copy(),
            linear_velocity=ekf.rotation.T @ ekf.velocity,
            angular_velocity=ekf.angular_velocity.copy(),
            pose_covariance=ekf.pose_covariance(),
            twist_covariance=ekf.twist_covariance(),
            in_contact=self.contact.in_contact.copy(),
            valid=not problems,
            problems=tuple(problems),
        )


def level(specific_force: np.ndarray) -> np.ndarray:
    """The rotation odom <- base with zero heading that makes `specific_force` (base axes, at
    rest: the ground's reaction to gravity) point up in odom."""
    f = np.asarray(specific_force, dtype=float)
    roll = math.atan2(f[1], f[2])
    pitch = math.atan2(-f[0], math.hypot(f[1], f[2]))
    return pin.rpy.rpyToMatrix(roll, pitch, 0.0)
