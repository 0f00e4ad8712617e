"""Typed WBC configuration from config/wbc.yaml: priorities and weights are data."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from curtainbot_wbc.exceptions import WbcConfigError
from curtainbot_wbc.plausibility import PlausibilityLimits

TASK_NAMES = ("end_effector", "trunk", "swing_feet", "posture", "torque", "contact_forces")
BACKENDS = ("daqp", "qpsolvers:daqp", "qpsolvers:proxqp", "qpsolvers:quadprog", "qpsolvers:osqp")


@dataclass(frozen=True)
class TaskGains:
    """Weight within its level and PD gains of one task (gains unused by regularizers)."""

    weight: float
    kp: np.ndarray
    kd: np.ndarray


@dataclass(frozen=True)
class WbcConfig:
    levels: tuple[tuple[str, ...], ...]  # task levels 2.. in priority order (level 1 is physics)
    rate: float  # [Hz]
    status_rate: float  # [Hz] wbc_status (each the latest cycle's), at most the rate
    stale_timeout: float  # [s]
    backend: str
    friction_coefficient: float
    normal_force_min: float  # [N]
    normal_force_max: float  # [N]
    contact_damping: float  # [1/s]
    limit_horizon: float  # [s]
    regularization: float
    integration_leak: float
    tasks: dict[str, TaskGains]
    plausibility: PlausibilityLimits = dataclasses.field(default_factory=PlausibilityLimits)

    @property
    def period(self) -> float:
        """Control period [s]."""
        return 1.0 / self.rate

    def level_of(self, task: str) -> int:
        """Priority level of a task (2 = first task level; level 1 is physics)."""
        for index, names in enumerate(self.levels):
            if task in names:
                return index + 2
        raise KeyError(task)


def _number(raw: dict[str, Any], key: str, positive: bool = True) -> float:
    if key not in raw:
        raise WbcConfigError(f"wbc config: missing key {key!r}")
    value = float(raw[key])
    if not math.isfinite(value) or (positive and value <= 0.0) or value < 0.0:
        raise WbcConfigError(f"wbc config: {key} must be a {'positive' if positive else 'non-negative'} number")
    return value


def parse_plausibility(raw: Any) -> PlausibilityLimits:
    """The `plausibility:` section; keys it leaves out keep PlausibilityLimits' defaults."""
    if raw is None:
        return PlausibilityLimits()
    if not isinstance(raw, dict):
        raise WbcConfigError("wbc config: plausibility must be a mapping")
    known = {item.name for item in dataclasses.fields(PlausibilityLimits)}
    unknown = sorted(set(raw) - known)
    if unknown:
        raise WbcConfigError(f"wbc config: unknown plausibility keys {unknown}; known: {', '.join(sorted(known))}")
    try:
        values = {key: (str(value) if key == "frame_id" else float(value)) for key, value in raw.items()}
    except (TypeError, ValueError) as error:
        raise WbcConfigError(f"wbc config: plausibility: {error}") from error
    return PlausibilityLimits(**values)


def parse_wbc_config(raw: dict[str, Any]) -> WbcConfig:
    """Validate the YAML's content; every task appears in exactly one level."""
    if not isinstance(raw, dict):
        raise WbcConfigError("wbc config: expected a mapping")
    levels = tuple(tuple(str(t) for t in level) for level in raw.get("levels", []))
    listed = [t for level in levels for t in level]
    unknown = set(listed) - set(TASK_NAMES)
    if unknown or sorted(listed) != sorted(TASK_NAMES) or any(not level for level in levels):
        raise WbcConfigError(
            f"wbc config: levels must list each of {', '.join(TASK_NAMES)} exactly once in non-empty levels; "
            f"got {levels}"
        )
    backend = str(raw.get("backend", "daqp"))
    if backend not in BACKENDS:
        raise WbcConfigError(f"wbc config: backend {backend!r} is not one of {', '.join(BACKENDS)}")
    tasks_raw = raw.get("tasks", {})
    tasks = {}
    for name, size in (("end_effector", 6), ("trunk", 6), ("swing_feet", 3), ("posture", 1)):
        entry = tasks_raw.get(name)
        if not isinstance(entry, dict):
            raise WbcConfigError(f"wbc config: missing tasks.{name}")
        kp = np.broadcast_to(np.asarray(entry.get("kp", 0.0), dtype=float), (size,)).copy()
        kd = np.broadcast_to(np.asarray(entry.get("kd", 0.0), dtype=float), (size,)).copy()
        if np.any(kp < 0) or np.any(kd < 0) or not np.all(np.isfinite(np.concatenate([kp, kd]))):
            raise WbcConfigError(f"wbc config: tasks.{name} gains must be finite and non-negative")
        tasks[name] = TaskGains(_number(entry, "weight"), kp, kd)
    for name in ("torque", "contact_forces"):
        entry = tasks_raw.get(name)
        if not isinstance(entry, dict):
            raise WbcConfigError(f"wbc config: missing tasks.{name}")
        tasks[name] = TaskGains(_number(entry, "weight"), np.zeros(1), np.zeros(1))
    config = WbcConfig(
        levels=levels,
        rate=_number(raw, "rate"),
        status_rate=_number(raw, "status_rate"),
        stale_timeout=_number(raw, "stale_timeout"),
        backend=backend,
        friction_coefficient=_number(raw, "friction_coefficient"),
        normal_force_min=_number(raw, "normal_force_min", positive=False),
        normal_force_max=_number(raw, "normal_force_max"),
        contact_damping=_number(raw, "contact_damping", positive=False),
        limit_horizon=_number(raw, "limit_horizon"),
        regularization=_number(raw, "regularization"),
        integration_leak=_number(raw, "integration_leak", positive=False),
        tasks=tasks,
        plausibility=parse_plausibility(raw.get("plausibility")),
    )
    if config.normal_force_min >= config.normal_force_max:
        raise WbcConfigError("wbc config: normal_force_min must be below normal_force_max")
    return config


def load_wbc_config(path: str | Path) -> WbcConfig:
    try:
        raw = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as error:
        raise WbcConfigError(f"{path}: cannot read wbc config: {error}") from error
    return parse_wbc_config(raw)


def default_wbc_config_path() -> Path:
    """config/wbc.yaml in the source tree, else as installed in share/curtainbot_wbc/config."""
    source_tree = Path(__file__).resolve().parents[3] / "config" / "wbc.yaml"
    if source_tree.is_file():
        return source_tree
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory("curtainbot_wbc")) / "config" / "wbc.yaml"
