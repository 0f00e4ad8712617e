"""The simulated machine's configuration (config/sim.yaml), typed and validated."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from curtainbot_sim.exceptions import SimConfigError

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
class SimConfig:
    physics: PhysicsConfig = PhysicsConfig()
    floor: FloorConfig = FloorConfig()
    panel: PanelConfig = PanelConfig()
    servo: ServoConfig = ServoConfig()
    timing: TimingConfig = TimingConfig()

    def with_floor(self, kind: str) -> SimConfig:
        return dataclasses.replace(
            self, floor=dataclasses.replace(self.floor, kind=_choice(kind, FLOOR_KINDS, "floor.kind"))
        )


def _choice(value: str, allowed: tuple[str, ...], where: str) -> str:
    if value not in allowed:
        raise SimConfigError(f"{where}: {value!r} is not one of {', '.join(allowed)}")
    return value


def _section(cls, raw: dict[str, Any] | None, where: str):
    raw = raw or {}
    names = {f.name: f for f in dataclasses.fields(cls)}
    unknown = set(raw) - set(names)
    if unknown:
        raise SimConfigError(f"{where}: unknown keys {sorted(unknown)}")
    values = {}
    for key, value in raw.items():
        default = getattr(cls(), key)
        if isinstance(default, tuple):
            value = tuple(float(v) for v in value)
            if len(value) != len(default):
                raise SimConfigError(f"{where}.{key}: expected {len(default)} values, got {len(value)}")
        elif isinstance(default, bool):
            value = bool(value)
        elif isinstance(default, int):
            value = int(value)
        elif isinstance(default, float):
            value = float(value)
        values[key] = value
    return cls(**values)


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
    )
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
    return config


def read_yaml(path: str | Path) -> dict[str, Any]:
    """A config file's mapping ({} when empty); SimConfigError naming the file otherwise."""
    path = Path(path)
    try:
        return yaml.safe_load(path.read_text()) or {}
    except (OSError, yaml.YAMLError) as error:
        raise SimConfigError(f"cannot read {path}: {error}") from error


def load_sim_config(path: str | Path) -> SimConfig:
    return parse_sim_config(read_yaml(path))
