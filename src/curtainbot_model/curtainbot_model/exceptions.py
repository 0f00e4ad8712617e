"""Exceptions of the robot model: one root, subclasses that carry what failed."""

from __future__ import annotations


class ModelError(Exception):
    """Root of every error raised by curtainbot_model."""


class ConfigError(ModelError):
    """The robot configuration is malformed or inconsistent (names the offending key)."""


class UnreachableError(ModelError):
    """A target lies outside a leg's or a cylinder's reachable set."""


class JointLimitError(UnreachableError):
    """An inverse-kinematics solution exists but violates a joint limit."""

    def __init__(self, message: str, joint: str, value: float, lower: float, upper: float) -> None:
        super().__init__(message)
        self.joint = joint
        self.value = value
        self.lower = lower
        self.upper = upper


class SingularConfigurationError(ModelError):
    """The map is singular here: a stretched or folded leg, a foot on the coxa axis, or a
    cylinder at dead centre (zero moment arm)."""
