"""Scenarios (config/scenarios.yaml): the world and start of a simulated run, the operator's
goal, and the bounds its metrics must meet. The simulation node builds the world from one;
the scenario runner sends its goal and judges the run."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import yaml

from curtainbot_sim.exceptions import SimConfigError
from curtainbot_sim.scene import MountKind
from curtainbot_sim.sim_config import read_yaml

ACTIONS = ("install_panel", "turn_in_place", "stand")


@dataclass(frozen=True)
class Goal:
    action: str
    task: MountKind | None = None
    target_position: np.ndarray | None = None  # ee_link at release in odom [m]
    target_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [rad]
    panel_mass: float = 0.0
    walk_velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [m/s, m/s, rad/s] in odom (vx, vy, wz)
    angle: float = 0.0  # [rad] turn_in_place
    angle_adjustment: tuple[float, float, float] = (
        0.0,
        0.0,
        0.0,
    )  # [rad] rotation vector in odom: the panel turned while walking

    @property
    def target_rotation(self) -> np.ndarray:
        """R = Rz(yaw) Ry(pitch) Rx(roll) (REP 103 fixed-axis roll, pitch, yaw)."""
        return pin.rpy.rpyToMatrix(*(float(a) for a in self.target_rpy))


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    floor: str
    start: tuple[float, float, float]  # base_link x [m], y [m], yaw [rad] in odom
    with_panel: bool
    goal: Goal
    bounds: dict[str, float] = field(default_factory=dict)  # metric name -> bound (unit in the metric)
    time_limit: float = 120.0  # [s] of sim time for the whole run
    fault: dict[str, Any] | None = None  # `fault:` as written; parsed by curtainbot_bringup.fault_injection

    @property
    def mount(self):
        from curtainbot_sim.scene import Mount

        if self.goal.action != "install_panel":
            return None
        return Mount(self.goal.task, np.asarray(self.goal.target_position, dtype=float), self.goal.target_rotation)


def _floats(value: Any, n: int, where: str) -> tuple[float, ...]:
    values = tuple(float(v) for v in value)
    if len(values) != n or not all(math.isfinite(v) for v in values):
        raise SimConfigError(f"{where}: expected {n} finite numbers, got {value!r}")
    return values


def _goal(raw: dict[str, Any], where: str) -> Goal:
    action = raw.get("action")
    if action not in ACTIONS:
        raise SimConfigError(f"{where}.action: {action!r} is not one of {', '.join(ACTIONS)}")
    if action == "install_panel":
        task = raw.get("task", "").upper()
        if task not in MountKind.__members__:
            raise SimConfigError(f"{where}.task: {raw.get('task')!r} is not wall, ceiling or floor")
        return Goal(
            action,
            MountKind[task],
            np.array(_floats(raw["target_position"], 3, f"{where}.target_position")),
            _floats(raw.get("target_rpy", (0, 0, 0)), 3, f"{where}.target_rpy"),
            float(raw.get("panel_mass", 100.0)),
            _floats(raw.get("walk_velocity", (0, 0, 0)), 3, f"{where}.walk_velocity"),
            angle_adjustment=_floats(raw.get("angle_adjustment", (0, 0, 0)), 3, f"{where}.angle_adjustment"),
        )
    if action == "turn_in_place":
        return Goal(action, angle=float(raw["angle"]))
    return Goal(action)


def parse_scenarios(raw: dict[str, Any]) -> dict[str, Scenario]:
    scenarios = {}
    for name, entry in (raw.get("scenarios") or {}).items():
        where = f"scenarios.{name}"
        try:
            scenarios[name] = Scenario(
                name=name,
                description=str(entry.get("description", "")),
                floor=str(entry.get("floor", "flat")),
                start=_floats(entry.get("start", (0, 0, 0)), 3, f"{where}.start"),
                with_panel=bool(entry.get("panel", True)),
                goal=_goal(entry["goal"], f"{where}.goal"),
                bounds={str(k): float(v) for k, v in (entry.get("bounds") or {}).items()},
                time_limit=float(entry.get("time_limit", 120.0)),
                fault=entry.get("fault"),
            )
        except (KeyError, TypeError, ValueError) as error:
            raise SimConfigError(f"{where}: {error!r}") from error
    if not scenarios:
        raise SimConfigError("no scenarios defined")
    return scenarios


def load_scenarios(path: str | Path) -> dict[str, Scenario]:
    return parse_scenarios(read_yaml(path))


def config_file(name: str, package: str) -> Path:
    """config/<name> in the source tree, else as installed in share/<package>/config."""
    source_tree = Path(__file__).resolve().parents[3] / "config" / name
    if source_tree.is_file():
        return source_tree
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory(package)) / "config" / name


def carry_arm_positions(planner_config: Path | None = None) -> tuple[float, ...]:
    """The planner's carry posture of arm_1..manip_3 (config/planner.yaml), where runs start."""
    path = planner_config or config_file("planner.yaml", "curtainbot_planner")
    raw = yaml.safe_load(Path(path).read_text())
    return tuple(float(v) for v in raw["planner"]["ros__parameters"]["arm"]["carry_joint_positions"])


def initial_state(robot, scenario: Scenario, arm_positions: tuple[float, ...]):
    """The machine at t = 0: standing on the nominal footholds at the scenario's start, arm in carry."""
    from curtainbot_model.model_report import standing_base_height, standing_leg_configuration
    from curtainbot_sim.scene import InitialState

    legs = standing_leg_configuration(robot)
    arm_names = [name for name in robot.joint_names if name not in legs]
    if len(arm_names) != len(arm_positions):
        raise SimConfigError(f"carry posture has {len(arm_positions)} values for {len(arm_names)} arm joints")
    arm = dict(zip(arm_names, arm_positions, strict=True))
    x, y, yaw = scenario.start
    return InitialState(
        np.array([x, y, standing_base_height(robot)]),
        yaw,
        np.array([legs[name] if name in legs else arm[name] for name in robot.joint_names]),
    )
