"""Shared fixtures of the WBC tests: the robot standing on its nominal footholds."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
import pytest

from curtainbot_model.config import RobotConfig, default_config_path, load_robot_config
from curtainbot_model.model_report import standing_base_height, standing_leg_configuration
from curtainbot_wbc.config import WbcConfig, default_wbc_config_path, load_wbc_config
from curtainbot_wbc.controller import WbcTargets, WholeBodyController
from curtainbot_wbc.dynamics import RobotState
from curtainbot_wbc.tasks import FootTarget, FrameTarget

ARM_POSTURE = {"arm_1": 0.0, "arm_2": 0.5, "arm_3": -1.0, "manip_1": 0.2, "manip_2": 0.0, "manip_3": 0.0}
TRIPOD_SWING = (1, 3, 5)  # leg2, leg4, leg6 swing; leg1, leg3, leg5 stand


@pytest.fixture(scope="session")
def robot() -> RobotConfig:
    return load_robot_config(default_config_path())


@pytest.fixture(scope="session")
def wbc_config() -> WbcConfig:
    return load_wbc_config(default_wbc_config_path())


@pytest.fixture(scope="session")
def standing_joints(robot: RobotConfig) -> np.ndarray:
    joints = {**standing_leg_configuration(robot), **ARM_POSTURE}
    return np.array([joints[name] for name in robot.joint_names])


@pytest.fixture
def standing_state(robot: RobotConfig, standing_joints: np.ndarray) -> RobotState:
    return RobotState.at_rest(standing_base_height(robot), standing_joints)


@pytest.fixture
def make_controller(
    robot: RobotConfig, wbc_config: WbcConfig, standing_joints: np.ndarray
) -> Callable[..., WholeBodyController]:
    def make(**overrides) -> WholeBodyController:
        return WholeBodyController(robot, dataclasses.replace(wbc_config, **overrides), standing_joints)

    return make


def targets_at_rest(
    controller: WholeBodyController, state: RobotState, payload: float = 0.0, swing: tuple[int, ...] = ()
) -> WbcTargets:
    """Targets that hold the current poses (feet in `swing` lifted 0 m: tracked in place)."""
    dyn = controller.dynamics
    q, v = dyn.configuration(state)
    dyn.update(q, v)
    feet = [
        FootTarget(i not in swing, dyn.frame_placement(frame).translation.copy(), np.zeros(3), np.zeros(3))
        for i, frame in enumerate(dyn.foot_frames)
    ]
    return WbcTargets(
        FrameTarget.at_rest(dyn.frame_placement(dyn.base_frame)),
        FrameTarget.at_rest(dyn.frame_placement(dyn.ee_frame)),
        feet,
        payload,
    )


@pytest.fixture
def rest_targets() -> Callable[..., WbcTargets]:
    return targets_at_rest
