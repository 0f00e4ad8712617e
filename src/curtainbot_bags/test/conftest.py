"""Shared fixtures of the bag tests: the robot config and a synthetic run with known values."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import can
import numpy as np
import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock

from curtainbot_bags.bag_writer import BagWriter
from curtainbot_model.config import RobotConfig, default_config_path, load_robot_config
from curtainbot_msgs.msg import (
    ContactForce,
    CylinderState,
    CylinderStates,
    EndEffectorTarget,
    TaskError,
    TrunkTarget,
    WbcLevelStatus,
    WbcStatus,
)

WALL_START = 1_700_000_000.0  # [s] log time of the run's first message
SIM_START = 100.0  # [s] sim time at the start


@pytest.fixture(scope="session")
def robot() -> RobotConfig:
    return load_robot_config(default_config_path())


def stamp(seconds: float) -> Time:
    sec = math.floor(seconds)
    return Time(sec=int(sec), nanosec=round((seconds - sec) * 1e9))


def ns(seconds: float) -> int:
    return round(seconds * 1e9)


@dataclass(frozen=True)
class KnownRun:
    """The values written into the synthetic run (what the analysis must report)."""

    duration: float = 2.0  # [s] of sim time
    ee_offset: float = 0.003  # [m] ground truth off the (moving) target, along y
    ee_angle: float = 0.002  # [rad] ground truth turned off the target, about z
    ee_speed: float = 0.1  # [m/s] target motion along x
    trunk_offset: float = 0.005  # [m]
    support_margin: float = 0.4  # [m] smallest
    solve_times: tuple[float, ...] = (0.2e-3, 0.3e-3, 0.1e-3)  # [s] levels 2, 3, 4
    stroke_margin: float = 0.004  # [m] of the tightest cylinder (index 7)
    force_use: float = 0.5  # [-] push of cylinder index 3 against its limit
    pressure_max: float = 18.0e6  # [Pa] chamber A of cylinder index 11
    can_latency: float = 0.0015  # [s] set-point to the next feedback
    real_time_factor: float = 0.5


def _yaw_quaternion(angle: float) -> tuple[float, float, float, float]:
    return 0.0, 0.0, math.sin(angle / 2.0), math.cos(angle / 2.0)


def write_known_run(directory: Path, robot: RobotConfig, known: KnownRun, can_log: bool = True) -> Path:
    """A bag of the graph's topics with `known` values (sim time = SIM_START + rtf x wall)."""
    bag = directory / "bag"
    rtf = known.real_time_factor

    def wall(sim: float) -> int:  # log time of a message stamped `sim`
        return ns(WALL_START + (sim - SIM_START) / rtf)

    messages: list[tuple[int, str, str, object]] = []
    steps = int(known.duration * 1000)
    for k in range(steps + 1):  # /clock at 1 kHz of sim time
        sim = SIM_START + k * 1e-3
        messages.append((wall(sim), "/clock", "rosgraph_msgs/msg/Clock", Clock(clock=stamp(sim))))
    yaw = 0.3
    for k in range(int(known.duration * 100) + 1):  # planner targets at 100 Hz
        sim = SIM_START + k * 0.01
        target = EndEffectorTarget()
        target.header.stamp, target.header.frame_id = stamp(sim), "odom"
        target.pose.position.x, target.pose.position.y, target.pose.position.z = (
            1.0 + known.ee_speed * k * 0.01,
            0.0,
            2.0,
        )
        (target.pose.orientation.x, target.pose.orientation.y, target.pose.orientation.z, target.pose.orientation.w) = (
            _yaw_quaternion(yaw)
        )
        messages.append((wall(sim) + 1000, "/end_effector_target", "curtainbot_msgs/msg/EndEffectorTarget", target))
        trunk = TrunkTarget()
        trunk.header.stamp, trunk.header.frame_id = stamp(sim), "odom"
        trunk.pose.position.z, trunk.pose.orientation.w = 0.84, 1.0
        messages.append((wall(sim) + 2000, "/trunk_target", "curtainbot_msgs/msg/TrunkTarget", trunk))
    for k in range(int(known.duration * 200)):  # measurements at 200 Hz, between the target samples
        sim = SIM_START + 0.0025 + k * 0.005
        truth = PoseStamped()
        truth.header.stamp, truth.header.frame_id = stamp(sim), "odom"
        truth.pose.position.x = 1.0 + known.ee_speed * (sim - SIM_START)
        truth.pose.position.y, truth.pose.position.z = known.ee_offset, 2.0
        (truth.pose.orientation.x, truth.pose.orientation.y, truth.pose.orientation.z, truth.pose.orientation.w) = (
            _yaw_quaternion(yaw + known.ee_angle)
        )
        messages.append((wall(sim) + 3000, "/sim/ee_pose", "geometry_msgs/msg/PoseStamped", truth))
        base = Odometry()
        base.header.stamp, base.header.frame_id, base.child_frame_id = stamp(sim), "odom", "base_link"
        base.pose.pose.position.x, base.pose.pose.position.z = known.trunk_offset, 0.84
        base.pose.pose.orientation.w = 1.0
        messages.append((wall(sim) + 4000, "/base_state", "nav_msgs/msg/Odometry", base))
        messages.append(
            (
                wall(sim) + 5000,
                "/cylinder_states",
                "curtainbot_msgs/msg/CylinderStates",
                _cylinder_states(robot, known, sim, k),
            )
        )
    for k in range(int(known.duration * 500)):  # WBC status at 500 Hz
        sim = SIM_START + k * 0.002
        messages.append((wall(sim) + 6000, "/wbc_status", "curtainbot_msgs/msg/WbcStatus", _status(known, sim, k)))
    messages.sort(key=lambda m: m[0])
    with BagWriter(bag) as writer:
        for log_time, topic, msgtype, message in messages:
            writer.write(topic, msgtype, log_time, serialize_message(message))
    if can_log:
        _write_can_log(directory / "can.blf", known)
    return bag


def _cylinder_states(robot: RobotConfig, known: KnownRun, sim: float, k: int) -> CylinderStates:
    msg = CylinderStates()
    msg.header.stamp = stamp(sim)
    for index, spec in enumerate(robot.cylinders):
        extension = 0.5 * spec.stroke + 0.01 * math.sin(k * 0.1)
        if index == 7:  # touches stroke - margin once
            extension = spec.stroke - known.stroke_margin if k == 10 else 0.8 * spec.stroke
        force = known.force_use * spec.max_push_force if (index == 3 and k == 20) else 0.1 * spec.max_push_force
        pressure_a = known.pressure_max if (index == 11 and k == 30) else 5.0e6
        msg.cylinders.append(
            CylinderState(
                name=spec.name,
                joint=spec.joint,
                length=spec.retracted_length + extension,
                extension=extension,
                pressure_a=pressure_a,
                pressure_b=1.0e6,
                force=force,
                length_setpoint=spec.retracted_length + extension,
                state=CylinderState.STATE_ACTIVE,
            )
        )
    return msg


def _status(known: KnownRun, sim: float, k: int) -> WbcStatus:
    msg = WbcStatus()
    msg.header.stamp, msg.header.frame_id = stamp(sim), "odom"
    msg.levels = [
        WbcLevelStatus(priority=p, tasks=[f"task{p}"], status=WbcLevelStatus.STATUS_SOLVED, solve_time=t)
        for p, t in zip((2, 3, 4), known.solve_times, strict=True)
    ]
    msg.cycle_time = sum(known.solve_times)
    msg.task_errors = [TaskError(name="end_effector", priority=2, weight=1.0, linear_error=0.007, angular_error=0.01)]
    msg.contact_forces = [ContactForce(leg_name=f"leg{i + 1}", friction_ratio=0.1 * (i + 1)) for i in range(6)]
    for i, force in enumerate(msg.contact_forces):
        force.force.z = 2000.0 + 100.0 * i
    msg.support_margin = known.support_margin + (0.1 if k % 2 else 0.0)
    return msg


def _write_can_log(path: Path, known: KnownRun) -> None:
    """Set-points of cylinders 0..2 at 200 Hz, each answered known.can_latency later."""
    logger = can.Logger(str(path))
    for k in range(200):
        t = WALL_START + k * 0.005
        for index in range(3):
            logger.on_message_received(
                can.Message(timestamp=t, arbitration_id=0x200 + index, data=bytes(8), is_extended_id=False)
            )
            logger.on_message_received(
                can.Message(
                    timestamp=t + known.can_latency, arbitration_id=0x300 + index, data=bytes(8), is_extended_id=False
                )
            )
    logger.stop()


@pytest.fixture
def known_run(tmp_path: Path, robot: RobotConfig) -> Callable[..., tuple[Path, KnownRun]]:
    def make(can_log: bool = True, **changes) -> tuple[Path, KnownRun]:
        known = KnownRun(**changes)
        return write_known_run(tmp_path, robot, known, can_log), known

    return make


def spacing(times_ns: np.ndarray) -> np.ndarray:
    return np.diff(np.asarray(times_ns, dtype=np.int64)) * 1e-9
