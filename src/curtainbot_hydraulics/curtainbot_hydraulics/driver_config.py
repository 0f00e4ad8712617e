"""The driver's parameters: typed, with defaults, validated (the node loads them from YAML)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

from curtainbot_hydraulics.bus_layout import LAYOUT_NAMES
from curtainbot_hydraulics.exceptions import HydraulicsConfigError


@dataclass(frozen=True)
class DriverConfig:
    """Parameters of hydraulics_driver. Times in seconds, rates in Hz, lengths in m."""

    interface: str = "virtual"  # python-can interface: socketcan on the robot, virtual in tests
    layout: str = "legs_left_right_arm"  # bus_layout.LAYOUT_NAMES
    channels: tuple[str, ...] = ("curtainbot_legs_left", "curtainbot_legs_right", "curtainbot_arm")
    bitrate: int = 1_000_000  # [bit/s] nominal
    fd: bool = False  # CAN FD with bit-rate switch
    data_bitrate: int = 0  # [bit/s] FD data phase; 0: same as bitrate
    setpoint_rate: float = 200.0  # [Hz] set-point frames per cylinder (token bucket, burst 2)
    feedback_rate: float = 200.0  # [Hz] expected feedback frames per cylinder (for the bus load)
    publish_rate: float = 200.0  # [Hz] joint_states / cylinder_states (the feedback rate)
    diagnostics_rate: float = 10.0  # [Hz] diagnostics (plus one at every state change)
    command_timeout: float = 0.0  # [s] watchdog; 0: three set-point periods
    heartbeat_period: float = 0.02  # [s] PC_Control period
    heartbeat_timeout: float = 0.1  # [s] controller heartbeat missing -> fault
    boot_timeout: float = 2.0  # [s] no controller heartbeat this long after opening the bus -> fault
    feedback_timeout: float = 0.1  # [s] a cylinder's feedback missing while the controller is alive -> fault
    stale_feedback_frames: int = 3  # consecutive frames with an unchanged counter -> fault
    max_checksum_errors: int = 0  # more checksum errors than this (since the last reset) -> fault
    enable_timeout: float = 1.0  # [s] axes must reach HOLD this soon after enable
    stopping_time: float = 0.1  # [s] HOLD commanded this long before DISABLE on a disable request
    max_activation_error: float = (
        0.02  # [m] HOLD -> ACTIVE only if every set-point is this close to the measured extension
    )
    max_command_age: float = 0.02  # [s] joint_commands stamped longer ago (on the driver's clock) are rejected
    max_command_future: float = 0.005  # [s] joint_commands stamped further ahead are rejected
    clamp_warning_margin: float = 0.005  # [m] of extension: a command clamped by more is a WARN (once per episode)
    status_rate: float = 50.0  # [Hz] driver_status (plus one at every state change)
    gripper_period: float = 0.02  # [s] PC_Gripper period (and at once on a change)
    vacuum_hold_threshold: float = 40000.0  # [Pa] below it, with the suction on and the panel present: VACUUM_LOST
    vacuum_build_time: float = 1.0  # [s] after suction on with the panel present, before a low vacuum is a fault
    reopen_backoff_initial: float = 0.05  # [s] first bus reopen delay, doubled per failure
    reopen_backoff_max: float = 2.0  # [s]
    max_bus_load: float = 0.70  # worst-case load per channel above which the driver warns
    can_log_file: str = ""  # python-can log (.blf, .asc, .log candump); empty: no log
    dbc_file: str = ""  # empty: the installed config/curtainbot.dbc
    robot_config: str = ""  # empty: the installed config/robot.yaml
    force_mode: str = "POSITION_FORCE_FF"  # SetpointMode name used for PC_Setpoint.mode (why: config/hydraulics.yaml)
    extra: dict[str, Any] = field(default_factory=dict, compare=False, repr=False)

    @property
    def setpoint_period(self) -> float:
        return 1.0 / self.setpoint_rate

    @property
    def effective_command_timeout(self) -> float:
        return self.command_timeout if self.command_timeout > 0.0 else 3.0 * self.setpoint_period

    def validate(self) -> DriverConfig:
        """Return self, or raise HydraulicsConfigError naming the first invalid parameter."""
        positive = [
            "setpoint_rate",
            "feedback_rate",
            "publish_rate",
            "diagnostics_rate",
            "heartbeat_period",
            "heartbeat_timeout",
            "boot_timeout",
            "feedback_timeout",
            "enable_timeout",
            "reopen_backoff_initial",
            "reopen_backoff_max",
            "max_activation_error",
            "max_bus_load",
            "max_command_age",
            "max_command_future",
            "clamp_warning_margin",
            "status_rate",
            "gripper_period",
            "vacuum_hold_threshold",
            "vacuum_build_time",
        ]
        for name in positive:
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise HydraulicsConfigError(f"parameter {name} = {value!r} must be a positive number")
        if self.command_timeout < 0 or self.stopping_time < 0:
            raise HydraulicsConfigError("command_timeout and stopping_time must be >= 0")
        if self.heartbeat_timeout <= self.heartbeat_period:
            raise HydraulicsConfigError(
                f"heartbeat_timeout {self.heartbeat_timeout} s must exceed heartbeat_period {self.heartbeat_period} s"
            )
        if self.layout not in LAYOUT_NAMES:
            raise HydraulicsConfigError(f"layout {self.layout!r} unknown; valid layouts: {', '.join(LAYOUT_NAMES)}")
        if not self.channels or any(not c for c in self.channels):
            raise HydraulicsConfigError("channels must name one python-can channel per layout channel")
        if self.stale_feedback_frames < 1 or self.max_checksum_errors < 0:
            raise HydraulicsConfigError("stale_feedback_frames must be >= 1 and max_checksum_errors >= 0")
        if self.force_mode not in ("POSITION", "POSITION_FORCE_FF", "POSITION_FORCE_LIMIT"):
            raise HydraulicsConfigError(
                f"force_mode {self.force_mode!r}; valid: POSITION, POSITION_FORCE_FF, POSITION_FORCE_LIMIT"
            )
        return self

    def as_parameters(self) -> dict[str, Any]:
        """The parameters as ROS parameter values (tuples as lists, no `extra`)."""
        values = asdict(self)
        values.pop("extra")
        values["channels"] = list(self.channels)
        return values


def parameter_names() -> tuple[str, ...]:
    return tuple(f.name for f in fields(DriverConfig) if f.name != "extra")


def merge_driver_config(overrides: dict[str, Any], base: DriverConfig | None = None) -> DriverConfig:
    """`base` (default: the defaults) with `overrides` applied, type-checked and validated."""
    base = base or DriverConfig()
    unknown = sorted(set(overrides) - set(parameter_names()))
    if unknown:
        raise HydraulicsConfigError(f"unknown driver parameters {unknown}; valid: {', '.join(parameter_names())}")
    converted: dict[str, Any] = {}
    for name, value in overrides.items():
        default = getattr(base, name)
        try:
            if isinstance(default, bool):
                if not isinstance(value, bool):
                    raise TypeError
                converted[name] = value
            elif isinstance(default, int):
                if isinstance(value, bool) or float(value) != int(value):
                    raise TypeError
                converted[name] = int(value)
            elif isinstance(default, float):
                if isinstance(value, bool):
                    raise TypeError
                converted[name] = float(value)
            elif isinstance(default, tuple):
                converted[name] = tuple(str(v) for v in value)
            else:
                converted[name] = str(value)
        except (TypeError, ValueError):
            raise HydraulicsConfigError(
                f"parameter {name} = {value!r} has the wrong type (expected {type(default).__name__})"
            ) from None
    return replace(base, **converted).validate()
