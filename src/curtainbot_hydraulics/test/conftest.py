"""Fixtures of the hydraulics tests: robot config, codec, a driver core looped with the simulated
controller on a fake clock (no ROS, no bus), and a real rclpy context."""

from __future__ import annotations

import itertools
import os
from collections.abc import Callable

import numpy as np
import pytest

from curtainbot_hydraulics.bus_layout import build_layout
from curtainbot_hydraulics.can_database import default_database_path
from curtainbot_hydraulics.codec import Codec
from curtainbot_hydraulics.driver_config import DriverConfig
from curtainbot_hydraulics.driver_core import HydraulicsDriverCore
from curtainbot_hydraulics.simulated_controller import SimulatedMotionController
from curtainbot_hydraulics.simulated_machine import nominal_extension
from curtainbot_model.config import RobotConfig, default_config_path, load_robot_config

_channel_ids = itertools.count()


@pytest.fixture(scope="session")
def robot() -> RobotConfig:
    return load_robot_config(default_config_path())


@pytest.fixture(scope="session")
def codec() -> Codec:
    return Codec.from_file(default_database_path())


@pytest.fixture(scope="session")
def nominal_q(robot: RobotConfig) -> np.ndarray:
    return np.array([0.5 * (j.lower + j.upper) for j in robot.joints])


class GripperStandIn:
    """MC_Gripper every 10 ms on the gripper's channel, for a simulated controller without a gripper.

    The simulated controller answers PC_Gripper itself once it has one (helper branch
    "machine"); until then the driver's tests feed the gripper's feedback from here."""

    def __init__(self, codec: Codec, channel: int) -> None:
        self.codec, self.channel = codec, channel
        self.suction_on, self.panel_present, self.vacuum, self.alarm = False, False, 0.0, False
        self.counter, self.next_time, self.silent = 0, 0.0, False

    def receive(self, frames) -> None:
        for f in frames:
            if f.name == "PC_Gripper":
                self.suction_on = int(self.codec.decode(f.frame_id, f.data).signals["suction"]) == 1

    def frames(self, t: float) -> list[tuple[int, int, bytes]]:
        if self.silent or t < self.next_time:
            return []
        self.next_time = max(self.next_time + 0.01, t)
        self.counter += 1
        values = {
            "vacuum": self.vacuum,
            "suction_on": float(self.suction_on),
            "panel_present": float(self.panel_present),
            "vacuum_alarm": float(self.alarm),
        }
        return [(self.channel, 0x3E0, self.codec.encode("MC_Gripper", values, self.counter))]


def simulated_gripper_missing(sim) -> bool:
    return getattr(sim, "gripper", None) is None


class ClosedLoop:
    """A driver core and the simulated controllers exchanging frames every `dt` on a fake clock."""

    def __init__(self, robot: RobotConfig, codec: Codec, config: DriverConfig, dt: float = 0.005) -> None:
        self.robot, self.dt, self.t = robot, dt, 0.0
        self.core = HydraulicsDriverCore(config, robot, codec, self.t)
        layout = build_layout(config.layout, robot.cylinder_names, config.bitrate, config.fd)
        self.sim = SimulatedMotionController(robot, codec, layout, nominal_extension(robot))
        self.sent: list = []  # every frame the driver sent: (t, OutFrame)
        self.command: Callable[[float], tuple] | None = None  # t -> (names, q, qd, tau)
        self.link_up = True
        channel = self.core.gripper.channel if self.core.gripper is not None else None
        missing = simulated_gripper_missing(self.sim) and channel is not None
        self.gripper = GripperStandIn(codec, channel) if missing else None

    def deliver(self, frames) -> None:
        for frame in frames:
            self.sent.append((self.t, frame))
        if self.link_up:  # the batched path, as the simulated machine node takes them
            self.sim.receive_frames([(f.channel, f.frame_id, f.data) for f in frames])
            if self.gripper is not None:
                self.gripper.receive(frames)

    def run(self, duration: float, until: Callable[[], bool] | None = None) -> bool:
        for _ in range(round(duration / self.dt)):
            if self.command is not None:
                names, q, qd, tau = self.command(self.t)
                self.deliver(self.core.handle_command(names, q, qd, tau, self.t))
            received = self.sim.advance(self.dt)
            if self.gripper is not None and self.link_up:
                received += self.gripper.frames(self.t)
            self.core.handle_frames(received, self.t)  # batched, as the node does
            self.deliver(self.core.tick(self.t))
            self.t += self.dt
            if until is not None and until():
                return True
        return until() if until is not None else True

    def hold_still(self) -> None:
        """Command the measured joint positions (what a WBC does before moving)."""
        feedback = self.core.joint_feedback()
        q = feedback.position.copy()
        names = list(self.robot.joint_names)
        self.command = lambda t: (names, q, np.zeros(24), np.zeros(24))

    def enable(self) -> None:
        self.run(0.1)
        self.hold_still()
        result, frames = self.core.request_enable(self.t)
        assert result.ok, result.message
        self.deliver(frames)
        assert self.run(1.0, lambda: self.core.machine.label == "ENABLED/ACTIVE"), self.core.machine.label


@pytest.fixture
def closed_loop(robot: RobotConfig, codec: Codec) -> Callable[..., ClosedLoop]:
    def make(**overrides) -> ClosedLoop:
        return ClosedLoop(robot, codec, DriverConfig(**overrides))

    return make


@pytest.fixture
def channel_names() -> tuple[str, ...]:
    """Virtual channel names of this test's own (virtual buses are process-global)."""
    k = next(_channel_ids)
    return tuple(f"hyd_test_{os.getpid()}_{k}_{name}" for name in ("legs_left", "legs_right", "arm"))
