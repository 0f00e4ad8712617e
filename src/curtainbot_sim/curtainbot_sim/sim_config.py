"""The simulated machine's configuration (config/sim.yaml), typed and validated."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from curtainbot_sim.exceptions import SimConfigError
from curtainbot_sim.machine_errors import MachineErrorsConfig
from curtainbot_sim.total_station import TotalStationConfig

FLOOR_KINDS = ("flat", "rough", "stepped")
INTEGRATORS = ("euler", "implicitfast", "implicit", "rk4")


@dataclass(frozen=True)
class PhysicsConfig:
    timestep: float = 0.001
    integrator: str = "implicitfast"
    ground_friction: float = 0.8
    contact_solref: tuple[float, float] = (0.01, 1.0)
    noslip_iterations: int = 10
    joint_damping: float = 200.0
    joint_armature: float = 0.5


@dataclass(frozen=True)
class FloorConfig:
    kind: str = "flat"
    rough_amplitude: float = 0.01
    rough_cell: float = 0.25
    step_height: float = 0.05
    step_x: float = 1.5
    seed: int = 7


@dataclass(frozen=True)
class PanelConfig:
    size: tuple[float, float, float] = (0.05, 1.0, 1.0)
    mass: float = 100.0
    capture_distance: float = 0.02
    fixture_gap: float = 0.005
    rack_clearance: float = 0.002
    cup_area: float = 0.08
    cup_friction: float = 0.5
    mount_engage_time: float = 0.2
    mount_engage_distance: float = 0.002
    mount_engage_angle: float = 0.0087


@dataclass(frozen=True)
class ServoConfig:
    valve_bandwidth: float = 40.0
    position_gain: float = 25.0
    deadband: float = 2e-5
    force_gain: float = 1.0


@dataclass(frozen=True)
class TimingConfig:
    publish_period: float = 0.002
    ground_truth_period: float = 0.01
    max_command_lag: float = 0.006
    max_target_lag: float = 0.03
    lockstep_timeout: float = 1.0
    real_time_factor: float = 1.0


@dataclass(frozen=True)
class ImuConfig:
    """The IMU on base_link: its mounting and the error model of `imu_model.ImuModel` (SI units;
    config/sim.yaml gives each number's datasheet figure)."""

    rate: float = 200.0  # [Hz] sample rate, a whole divisor of the physics rate
    position: tuple[float, float, float] = (0.25, 0.0, 0.15)  # [m] imu_link's origin in base_link
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [rad] imu_link in base_link (URDF's roll-pitch-yaw)
    seed: int = 11  # turn-on biases and noise of a run
    gyro_noise_density: float = 5.818e-5  # [rad/s/sqrt(Hz)] angle random walk
    gyro_bias_instability: float = 2.424e-5  # [rad/s]
    gyro_turn_on_bias: float = 1.745e-3  # [rad/s] 1 sigma per axis
    gyro_resolution: float = 1.332e-4  # [rad/s] LSB (0: no quantisation)
    accel_noise_density: float = 8.333e-4  # [m/s^2/sqrt(Hz)] velocity random walk
    accel_bias_instability: float = 4.9e-4  # [m/s^2]
    accel_turn_on_bias: float = 9.81e-3  # [m/s^2] 1 sigma per axis
    accel_resolution: float = 1.197e-3  # [m/s^2] LSB (0: no quantisation)
    bias_time: float = 100.0  # [s] the bias random walk's 1-sigma excursion over this time is the instability


# A second instrument on a prism on the suction frame (in ee_link), for the final docking.
SUCTION_PRISM = TotalStationConfig(prism=(-0.1, 0.0, 0.2), seed=17)


@dataclass(frozen=True)
class SimConfig:
    physics: PhysicsConfig = PhysicsConfig()
    floor: FloorConfig = FloorConfig()
    panel: PanelConfig = PanelConfig()
    servo: ServoConfig = ServoConfig()
    timing: TimingConfig = TimingConfig()
    imu: ImuConfig = ImuConfig()
    total_station: TotalStationConfig = dataclasses.field(default_factory=TotalStationConfig)
    suction_prism: TotalStationConfig = SUCTION_PRISM
    machine_errors: MachineErrorsConfig = dataclasses.field(default_factory=MachineErrorsConfig)

    def with_floor(self, kind: str) -> SimConfig:
        return dataclasses.replace(
            self, floor=dataclasses.replace(self.floor, kind=_choice(kind, FLOOR_KINDS, "floor.kind"))
        )


def _choice(value: str, allowed: tuple[str, ...], where: str) -> str:
    if value not in allowed:
        raise SimConfigError(f"{where}: {value!r} is not one of {', '.join(allowed)}")
    return value


def _value(default: Any, value: Any, where: str) -> Any:
    """`value` as the type of the field's default; SimConfigError naming the key otherwise
    (a bare ValueError from float('abc') would not say which of the file's numbers is wrong)."""
    try:
        if isinstance(default, tuple):
            if isinstance(value, str | bytes | dict) or not hasattr(value, "__len__"):
                raise TypeError(f"expected a list of {len(default)} numbers")
            if len(value) != len(default):
                raise SimConfigError(f"{where}: expected {len(default)} values, got {len(value)}")
            return tuple(_value(d, v, f"{where}[{i}]") for i, (d, v) in enumerate(zip(default, value, strict=True)))
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise TypeError("expected true or false")
            return value
        if isinstance(default, int):
            if isinstance(value, bool) or not float(value).is_integer():
                raise TypeError("expected a whole number")
            return value if isinstance(value, int) else int(float(value))
        if isinstance(default, float):
            if isinstance(value, bool):
                raise TypeError("expected a number")
            return float(value)  # also YAML 1.1's strings like 1e-3
    except (TypeError, ValueError, OverflowError) as error:
        raise SimConfigError(f"{where}: {value!r} is not valid ({error})") from error
    return value


def _section(cls, raw: dict[str, Any] | None, where: str, base: Any = None):
    """The section's dataclass: `base` (default: the class's defaults) with the keys given."""
    raw = raw or {}
    if not isinstance(raw, dict):
        raise SimConfigError(f"{where}: expected a mapping of keys, got {raw!r}")
    names = {f.name: f for f in dataclasses.fields(cls)}
    unknown = set(raw) - set(names)
    if unknown:
        raise SimConfigError(f"{where}: unknown keys {sorted(unknown)}")
    defaults = cls() if base is None else base
    values = {key: _value(getattr(defaults, key), value, f"{where}.{key}") for key, value in raw.items()}
    return dataclasses.replace(defaults, **values)


def parse_sim_config(raw: dict[str, Any]) -> SimConfig:
    unknown = set(raw) - {f.name for f in dataclasses.fields(SimConfig)}
    if unknown:
        raise SimConfigError(f"sim config: unknown sections {sorted(unknown)}")
    config = SimConfig(
        physics=_section(PhysicsConfig, raw.get("physics"), "physics"),
        floor=_section(FloorConfig, raw.get("floor"), "floor"),
        panel=_section(PanelConfig, raw.get("panel"), "panel"),
        servo=_section(ServoConfig, raw.get("servo"), "servo"),
        timing=_section(TimingConfig, raw.get("timing"), "timing"),
        imu=_section(ImuConfig, raw.get("imu"), "imu"),
        total_station=_section(TotalStationConfig, raw.get("total_station"), "total_station"),
        suction_prism=_section(TotalStationConfig, raw.get("suction_prism"), "suction_prism", SUCTION_PRISM),
        machine_errors=_section(MachineErrorsConfig, raw.get("machine_errors"), "machine_errors"),
    )
    try:
        config.total_station.validate()
        config.suction_prism.validate("suction_prism")
        config.machine_errors.validate()
    except ValueError as error:
        raise SimConfigError(str(error)) from error
    _choice(config.floor.kind, FLOOR_KINDS, "floor.kind")
    _choice(config.physics.integrator, INTEGRATORS, "physics.integrator")
    positive = {
        "physics.timestep": config.physics.timestep,
        "panel.mass": config.panel.mass,
        "timing.publish_period": config.timing.publish_period,
        "timing.ground_truth_period": config.timing.ground_truth_period,
        "panel.cup_area": config.panel.cup_area,
        "panel.cup_friction": config.panel.cup_friction,
        "panel.mount_engage_distance": config.panel.mount_engage_distance,
        "panel.mount_engage_angle": config.panel.mount_engage_angle,
        **{f"panel.size[{i}]": v for i, v in enumerate(config.panel.size)},
    }
    for where, value in positive.items():
        if not value > 0.0:
            raise SimConfigError(f"{where} must be positive, got {value}")
    if config.panel.mount_engage_time < 0.0:
        raise SimConfigError("panel.mount_engage_time must not be negative")
    if config.timing.publish_period < config.physics.timestep:
        raise SimConfigError("timing.publish_period must be at least physics.timestep")
    timing = config.timing
    if config.physics.noslip_iterations < 0:
        raise SimConfigError("physics.noslip_iterations must not be negative")
    if min(timing.real_time_factor, timing.max_command_lag, timing.max_target_lag, timing.lockstep_timeout) < 0.0:
        raise SimConfigError(
            "timing.real_time_factor, max_command_lag, max_target_lag and lockstep_timeout must not be negative"
        )
    _check_imu(config.imu, config.physics.timestep)
    return config


def _check_imu(imu: ImuConfig, timestep: float) -> None:
    """The IMU samples on the physics time grid: its period is a whole number of physics steps."""
    for key in ("rate", "bias_time"):
        if not getattr(imu, key) > 0.0:
            raise SimConfigError(f"imu.{key} must be positive, got {getattr(imu, key)}")
    for field in dataclasses.fields(ImuConfig):
        value = getattr(imu, field.name)
        if field.name.startswith(("gyro_", "accel_")) and not value >= 0.0:  # also NaN
            raise SimConfigError(f"imu.{field.name} must not be negative, got {value}")
    for key in ("position", "rpy"):
        if not all(math.isfinite(v) for v in getattr(imu, key)):
            raise SimConfigError(f"imu.{key} must be finite, got {getattr(imu, key)}")
    steps = 1.0 / (imu.rate * timestep)
    if steps < 1.0 - 1e-9 or abs(steps - round(steps)) > 1e-6 * steps:
        raise SimConfigError(
            f"imu.rate: {imu.rate:g} Hz is not the physics rate {1.0 / timestep:g} Hz divided by a whole number "
            "(the IMU samples on the physics time grid)"
        )


def read_yaml(path: str | Path) -> dict[str, Any]:
    """A config file's mapping ({} when empty); SimConfigError naming the file otherwise."""
    path = Path(path)
    try:
        return yaml.safe_load(path.read_text()) or {}
    except (OSError, yaml.YAMLError) as error:
        raise SimConfigError(f"cannot read {path}: {error}") from error


def load_sim_config(path: str | Path) -> SimConfig:
    return parse_sim_config(read_yaml(path))
