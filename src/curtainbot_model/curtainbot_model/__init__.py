"""CurtainBot robot model: configuration, generated URDF, leg kinematics, cylinder geometry.

Plain Python over numpy: no ROS import, so every node package and every test can use it.
"""

from curtainbot_model.config import CylinderSpec, JointSpec, LegSpec, RobotConfig, load_robot_config
from curtainbot_model.cylinder_geometry import CylinderGeometry
from curtainbot_model.cylinder_set import CylinderSet
from curtainbot_model.exceptions import (
    ConfigError,
    JointLimitError,
    ModelError,
    SingularConfigurationError,
    UnreachableError,
)
from curtainbot_model.leg_kinematics import LegKinematics

__all__ = [
    "ConfigError",
    "CylinderGeometry",
    "CylinderSet",
    "CylinderSpec",
    "JointLimitError",
    "JointSpec",
    "LegKinematics",
    "LegSpec",
    "ModelError",
    "RobotConfig",
    "SingularConfigurationError",
    "UnreachableError",
    "load_robot_config",
]
