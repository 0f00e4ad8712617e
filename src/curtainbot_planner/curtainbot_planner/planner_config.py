"""Typed planner configuration: defaults in code, config/planner.yaml merged over them.

Every number is a choice of ours for a ~1.3 t hydraulic hexapod (the paper gives none);
`config/planner.yaml` documents each one. The node declares one ROS parameter per field
(`gait.cycle_time`, ...) so that the same YAML is its parameter file.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from curtainbot_planner.docking_correction import DockingCorrectionConfig
from curtainbot_planner.exceptions import PlannerConfigError

GAIT_PATTERNS = ("tripod", "ripple", "wave")


@dataclass(frozen=True)
class GaitConfig:
    pattern: str = "tripod"  # one of GAIT_PATTERNS
    cycle_time: float = 4.0  # [s] one full gait cycle
    duty_factor: float = 0.5  # [-] fraction of the cycle a leg is in stance
    step_height: float = 0.10  # [m] swing apex above the higher of lift-off and touch-down
    stride: float = 0.30  # [m] largest foot displacement relative to the trunk during one stance
    skip_step_below: float = 0.002  # [m] a foothold closer than this to the foot is not stepped to


@dataclass(frozen=True)
class TrunkConfig:
    standing_height: float = 0.84  # [m] base_link above the ground when standing
    min_height: float = 0.70  # [m] lowest trunk height the arm may ask for
    max_height: float = 0.98  # [m] highest trunk height the arm may ask for
    max_pitch: float = 0.08  # [rad] largest trunk pitch the arm may ask for
    posture_candidates: int = 8  # [-] trunk heights tried per pitch when serving the arm
    ramp_time: float = 3.0  # [s] velocity ramps (start, stop, cmd_vel changes)
    posture_time: float = 3.0  # [s] height / pitch change at the start of a task
    foothold_radius: float = 0.93  # [m] nominal foothold from the coxa axis, in the leg frame
    ground_height: float = 0.0  # [m] flat ground z in odom
    velocity_command_horizon: float = 1.0  # [s] a cmd_vel is followed this long, then the trunk stops


@dataclass(frozen=True)
class StabilityConfig:
    margin: float = 0.10  # [m] COM ground projection at least this far inside the support polygon


@dataclass(frozen=True)
class ArmConfig:
    carry_joint_positions: tuple[float, ...] = (0.0, 0.6, -1.35, 0.75, 0.0, 0.0)  # [rad] arm_1..manip_3
    ik_position_tolerance: float = 1.0e-3  # [m]
    ik_orientation_tolerance: float = 2.0e-3  # [rad]
    ik_iterations: int = 100  # [-] cold start; warm starts stop as soon as the tolerance is met
    ik_damping: float = 1.0e-3  # [-] damped least squares lambda


@dataclass(frozen=True)
class PhaseConfig:
    """One installation phase: planned duration, tolerance checked at its end, timeout."""

    duration: float  # [s]
    position_tolerance: float  # [m]
    orientation_tolerance: float  # [rad]
    timeout: float  # [s] the phase fails when its tolerance is not met this long after it began


def _default_phases() -> dict[str, PhaseConfig]:
    return {
        "pick": PhaseConfig(2.0, 0.010, 0.02, 6.0),
        "lift": PhaseConfig(3.0, 0.010, 0.02, 8.0),
        "approach": PhaseConfig(6.0, 0.010, 0.02, 14.0),
        "adjust": PhaseConfig(4.0, 0.005, 0.0087, 10.0),
        "align": PhaseConfig(4.0, 0.005, 0.0087, 10.0),
        "dock": PhaseConfig(5.0, 0.003, 0.0087, 12.0),
        "transfer": PhaseConfig(1.5, 0.003, 0.0087, 4.0),
        "release": PhaseConfig(1.5, 0.003, 0.0087, 4.0),
        "retract": PhaseConfig(3.0, 0.010, 0.02, 8.0),
    }


PHASE_NAMES = ("pick", "lift", "approach", "adjust", "align", "dock", "transfer", "release", "retract")
INSTALL_PHASES = tuple(n for n in PHASE_NAMES if n != "adjust")  # a goal without an angle adjustment


@dataclass(frozen=True)
class TaskConfig:
    lift_height: float = 0.15  # [m] lift after pick, along odom +z
    approach_standoff: float = 0.15  # [m] approach ends this far before the target, along -x of the target
    dock_standoff: float = 0.04  # [m] align ends here; the slow dock covers the rest
    retract_distance: float = 0.15  # [m] back along -x of the target after release
    phases: dict[str, PhaseConfig] = field(default_factory=_default_phases)


@dataclass(frozen=True)
class TurnConfig:
    final_heading_tolerance: float = 0.01745  # [rad] 1 deg
    drift_tolerance: float = 0.05  # [m]


@dataclass(frozen=True)
class WalkConfig:
    position_tolerance: float = 0.05  # [m]
    heading_tolerance: float = 0.0349  # [rad] 2 deg
    max_distance: float = 20.0  # [m] a walk_to farther than this is refused at once


@dataclass(frozen=True)
class HealthConfig:
    """Goal supervision: the machine follows only while both status topics are fresh and OK."""

    status_timeout: float = 0.25  # [s] driver_status / wbc_status older than this: the machine is not following
    abort_timeout: float = 2.0  # [s] a goal paused this long for lost health aborts (the panel held)


@dataclass(frozen=True)
class ReleaseConfig:
    """The release gate: suction off only when the mount carries the panel."""

    max_carried_fraction: float = 0.3  # [-] of the panel mass the arm may still carry at release


@dataclass(frozen=True)
class PlannerConfig:
    rate: float = 100.0  # [Hz] target sampling rate
    state_timeout: float = 0.5  # [s] base_state / joint_states older than this are stale
    feedback_rate: float = 10.0  # [Hz]
    stop_time: float = 2.0  # [s] smooth stop on cancel / stale state
    gait: GaitConfig = field(default_factory=GaitConfig)
    trunk: TrunkConfig = field(default_factory=TrunkConfig)
    stability: StabilityConfig = field(default_factory=StabilityConfig)
    arm: ArmConfig = field(default_factory=ArmConfig)
    task: TaskConfig = field(default_factory=TaskConfig)
    turn: TurnConfig = field(default_factory=TurnConfig)
    walk: WalkConfig = field(default_factory=WalkConfig)
    health: HealthConfig = field(default_factory=HealthConfig)
    release: ReleaseConfig = field(default_factory=ReleaseConfig)
    docking_correction: DockingCorrectionConfig = field(default_factory=DockingCorrectionConfig)

    def __post_init__(self) -> None:
        validate_planner_config(self)


def validate_planner_config(config: PlannerConfig) -> None:
    """Raise PlannerConfigError naming the first bad key."""

    def positive(key: str, value: float) -> None:
        if not (math.isfinite(value) and value > 0.0):
            raise PlannerConfigError(f"{key} must be a positive finite number, got {value!r}")

    for key in ("rate", "state_timeout", "feedback_rate", "stop_time"):
        positive(key, getattr(config, key))
    gait = config.gait
    if gait.pattern not in GAIT_PATTERNS:
        raise PlannerConfigError(f"gait.pattern {gait.pattern!r} is not one of {list(GAIT_PATTERNS)}")
    for key in ("cycle_time", "step_height", "stride"):
        positive(f"gait.{key}", getattr(gait, key))
    if not 0.0 < gait.duty_factor < 1.0:
        raise PlannerConfigError(f"gait.duty_factor must be in (0, 1), got {gait.duty_factor}")
    trunk = config.trunk
    if not trunk.min_height <= trunk.standing_height <= trunk.max_height:
        raise PlannerConfigError("trunk: need min_height <= standing_height <= max_height")
    for key in ("ramp_time", "posture_time", "foothold_radius", "velocity_command_horizon"):
        positive(f"trunk.{key}", getattr(trunk, key))
    if trunk.posture_candidates < 1:
        raise PlannerConfigError("trunk.posture_candidates must be >= 1")
    if not config.stability.margin >= 0.0:
        raise PlannerConfigError(f"stability.margin must be >= 0, got {config.stability.margin}")
    if len(config.arm.carry_joint_positions) != 6:
        raise PlannerConfigError("arm.carry_joint_positions needs 6 values (arm_1..manip_3)")
    missing = set(PHASE_NAMES) - set(config.task.phases)
    if missing:
        raise PlannerConfigError(f"task.phases lacks {sorted(missing)}; phases are {list(PHASE_NAMES)}")
    for name, phase in config.task.phases.items():
        if name not in PHASE_NAMES:
            raise PlannerConfigError(f"task.phases.{name} is not one of {list(PHASE_NAMES)}")
        for key in ("duration", "position_tolerance", "orientation_tolerance", "timeout"):
            positive(f"task.phases.{name}.{key}", getattr(phase, key))
        if phase.timeout < phase.duration:
            raise PlannerConfigError(f"task.phases.{name}.timeout must be >= its duration")
    positive("walk.max_distance", config.walk.max_distance)
    positive("health.status_timeout", config.health.status_timeout)
    positive("health.abort_timeout", config.health.abort_timeout)
    if not 0.0 <= config.release.max_carried_fraction < 1.0:
        raise PlannerConfigError(
            f"release.max_carried_fraction must be in [0, 1), got {config.release.max_carried_fraction}"
        )
    if not config.task.dock_standoff < config.task.approach_standoff:
        raise PlannerConfigError("task.dock_standoff must be smaller than task.approach_standoff")
    try:
        config.docking_correction.validate()
    except ValueError as error:
        raise PlannerConfigError(str(error)) from error


def _merge(cls: type, defaults: Any, raw: Any, where: str) -> Any:
    if not isinstance(raw, dict):
        raise PlannerConfigError(f"{where or 'planner config'} must be a mapping, got {type(raw).__name__}")
    if cls is dict:  # the phases table
        merged = dict(defaults)
        for name, entry in raw.items():
            base = merged.get(name, PhaseConfig(1.0, 0.01, 0.01, 1.0))
            merged[name] = _merge(PhaseConfig, base, entry, f"{where}.{name}")
        return merged
    fields = {f.name: f for f in dataclasses.fields(cls)}
    values = {}
    for key, value in raw.items():
        if key not in fields:
            raise PlannerConfigError(f"unknown key {where + '.' if where else ''}{key}; valid: {sorted(fields)}")
        current = getattr(defaults, key)
        if dataclasses.is_dataclass(current) or isinstance(current, dict):
            sub_cls = dict if isinstance(current, dict) else type(current)
            values[key] = _merge(sub_cls, current, value, f"{where}.{key}".lstrip("."))
        elif isinstance(current, tuple):
            values[key] = tuple(float(x) for x in value)
        elif isinstance(current, str):
            values[key] = str(value)
        elif isinstance(current, int) and not isinstance(current, bool):
            values[key] = int(value)
        else:
            values[key] = float(value)
    try:
        return dataclasses.replace(defaults, **values)
    except PlannerConfigError as error:
        raise PlannerConfigError(f"{where}: {error}") from error


def planner_config_from_dict(raw: dict[str, Any]) -> PlannerConfig:
    """Merge a (possibly partial) nested mapping over the defaults and validate."""
    return _merge(PlannerConfig, PlannerConfig(), raw or {}, "")


def load_planner_config(path: str | Path) -> PlannerConfig:
    """Load config/planner.yaml (ROS parameter file layout: planner: ros__parameters: {...})."""
    raw = yaml.safe_load(Path(path).read_text()) or {}
    if "planner" in raw:
        raw = raw["planner"].get("ros__parameters", {})
    raw = {k: v for k, v in raw.items() if k != "use_sim_time"}
    return planner_config_from_dict(raw)


def default_planner_config_path() -> Path:
    """config/planner.yaml of the install space, or of the source tree."""
    try:
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory("curtainbot_planner")) / "config" / "planner.yaml"
    except Exception:
        return Path(__file__).resolve().parents[3] / "config" / "planner.yaml"


def flatten_planner_config(config: PlannerConfig) -> dict[str, Any]:
    """Dotted parameter names -> values (the node's ROS parameters)."""
    flat: dict[str, Any] = {}

    def walk(prefix: str, value: Any) -> None:
        if dataclasses.is_dataclass(value):
            for f in dataclasses.fields(value):
                walk(f"{prefix}{f.name}.", getattr(value, f.name))
        elif isinstance(value, dict):
            for name, entry in value.items():
                walk(f"{prefix}{name}.", entry)
        else:
            flat[prefix[:-1]] = list(value) if isinstance(value, tuple) else value

    walk("", config)
    return flat


def unflatten_parameters(flat: dict[str, Any]) -> dict[str, Any]:
    nested: dict[str, Any] = {}
    for key, value in flat.items():
        node = nested
        *parents, leaf = key.split(".")
        for parent in parents:
            node = node.setdefault(parent, {})
        node[leaf] = value
    return nested
