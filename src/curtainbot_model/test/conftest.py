"""Shared fixtures of the robot-model tests: the installed config and its Pinocchio model."""

from __future__ import annotations

from pathlib import Path

import pinocchio as pin
import pytest

from curtainbot_model.config import RobotConfig, default_config_path, load_robot_config


@pytest.fixture(scope="session")
def config() -> RobotConfig:
    return load_robot_config(default_config_path())


@pytest.fixture(scope="session")
def urdf_path() -> Path:
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory("curtainbot_model")) / "urdf" / "curtainbot.urdf"


@pytest.fixture(scope="session")
def pin_model(urdf_path: Path) -> pin.Model:
    return pin.buildModelFromUrdf(str(urdf_path), pin.JointModelFreeFlyer())
