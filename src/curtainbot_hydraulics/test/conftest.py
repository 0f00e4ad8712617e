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
        self.lost_ids: set[int] = set()  # ids of controller frames that never reach the driver (a silent gripper)

    def deliver(self, frames) -> None:
        for frame in frames:
            self.sent.append((self.t, frame))
        if self.link_up:  # the batched path, as the simulated machine node takes them
            self.sim.receive_frames([(f.channel, f.frame_id, f.data) for f in frames])

    def run(self, duration: float, until: Callable[[], bool] | None = None) -> bool:
        for _ in range(round(duration / self.dt)):
            if self.command is not None:
                names, q, qd, tau = self.command(self.t)
                self.deliver(self.core.handle_command(names, q, qd, tau, self.t))
            received = [f for f in self.sim.advance(self.dt) if f[1] not in self.lost_ids]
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
