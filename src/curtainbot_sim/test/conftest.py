"""Shared fixtures of the simulation tests: the robot, the configs, a machine at its start."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from curtainbot_hydraulics.bus_layout import build_layout
from curtainbot_hydraulics.can_database import default_database_path
from curtainbot_hydraulics.codec import Codec
from curtainbot_hydraulics.driver_config import DriverConfig
from curtainbot_model.config import RobotConfig, default_config_path, load_robot_config
from curtainbot_sim.machine import SimulatedMachine
from curtainbot_sim.scenarios import Scenario, carry_arm_positions, config_file, initial_state, load_scenarios
from curtainbot_sim.sim_config import SimConfig, load_sim_config


@pytest.fixture(scope="session")
def robot() -> RobotConfig:
    return load_robot_config(default_config_path())


@pytest.fixture(scope="session")
def sim_config() -> SimConfig:
    return load_sim_config(config_file("sim.yaml", "curtainbot_sim"))


@pytest.fixture(scope="session")
def sim_with_errors(sim_config) -> SimConfig:
    """The configured simulation on a machine that is not its model (machine_errors on)."""
    return dataclasses.replace(sim_config, machine_errors=dataclasses.replace(sim_config.machine_errors, enabled=True))


@pytest.fixture(scope="session")
def scenarios() -> dict[str, Scenario]:
    return load_scenarios(config_file("scenarios.yaml", "curtainbot_sim"))


@pytest.fixture(scope="session")
def codec() -> Codec:
    return Codec.from_file(default_database_path())


@pytest.fixture(scope="session")
def driver_config() -> DriverConfig:
    return DriverConfig()


@pytest.fixture
def make_machine(robot, sim_config, codec, driver_config, scenarios):
    def make(scenario: str = "stand", sim: SimConfig | None = None, **kwargs) -> SimulatedMachine:
        layout = build_layout(driver_config.layout, robot.cylinder_names, driver_config.bitrate, driver_config.fd)
        chosen = scenarios[scenario]
        kwargs.setdefault("with_panel", chosen.with_panel)
        kwargs.setdefault("mount", chosen.mount)
        return SimulatedMachine(
            robot, sim or sim_config, codec, layout, initial_state(robot, chosen, carry_arm_positions()), **kwargs
        )

    return make


def repository_root() -> Path:
    return Path(__file__).resolve().parents[3]


def random_joint_positions(robot: RobotConfig, rng: np.random.Generator) -> np.ndarray:
    return np.array([rng.uniform(j.lower, j.upper) for j in robot.joints])
