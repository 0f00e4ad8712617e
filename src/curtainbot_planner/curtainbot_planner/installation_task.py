"""Installation tasks as phased end-effector plans in the world frame.

Wall (vertical panel onto a facade mark: ee_link x horizontal, pointing at the facade),
ceiling (panel overhead, pressed upward: ee_link x up) and floor (laid face-up onto the
floor: ee_link x down). The panel target is ee_link's pose at release. The phases, each
rest-to-rest (so a phase boundary never steps a target):

    pick      hold the start pose; the node requests suction on and holds the plan at the
              phase's end until the gripper reports the panel held (the WBC carries the
              panel's mass from here)
    lift      up by lift_height
    approach  to the approach standoff (approach_standoff before the target along its -x),
              turning the panel to the target orientation on the way
    adjust    only when the goal commands an angle adjustment: the approach ends with the
              panel turned by -adjustment from the target orientation, and this phase
              turns it by +adjustment onto it, the position held at the standoff in odom
              (the paper's walking-while-adjusting: the trunk keeps walking meanwhile)
    align     close to the dock standoff with the orientation held on the target's, so the
              panel arrives square to the mark (the tolerance here is the fine one)
    dock      the slow final approach along the target's x onto the mark / surface
    transfer  hold at the target, suction still on, while the WBC's payload ramps from the
              panel mass to 0 over the phase's duration: the mount's clips take the load
    release   hold at the target; the node's release gate must grant it (machine healthy,
              ee_link at the mark as measured, the arm no longer carrying the panel), then
              suction off, confirmed by the gripper before the retract (the target's
              suction_on stays true through this phase: whoever reads it never lets go
              before the gate)
    retract   back along -x by retract_distance

Each phase carries its position / orientation tolerance (checked at its end) and its
timeout (from its start).
"""

from __future__ import annotations

import enum
import math

import numpy as np
import pinocchio as pin

from curtainbot_planner.end_effector_plan import EndEffectorPlan, Phase, PoseSegment
from curtainbot_planner.exceptions import InfeasibleGoalError
from curtainbot_planner.planner_config import TaskConfig

ORIENTATION_SLACK = math.radians(10.0)  # [rad] how far a target's x axis may deviate from the task's


class TaskType(enum.IntEnum):
    WALL = 0  # InstallPanel.Goal.TASK_WALL
    CEILING = 1
    FLOOR = 2


def check_task_target(task: TaskType, target_rotation: np.ndarray) -> None:
    """Reject a target whose ee_link x axis does not suit the task (with the reason)."""
    x_axis = np.asarray(target_rotation)[:, 0]
    if task is TaskType.WALL:
        tilt = abs(math.asin(max(-1.0, min(1.0, float(x_axis[2])))))
        if tilt > ORIENTATION_SLACK:
            raise InfeasibleGoalError(
                f"wall target: ee_link x must be horizontal (pointing at the facade), it is tilted "
                f"{math.degrees(tilt):.1f} deg"
            )
        return
    wanted = np.array([0.0, 0.0, 1.0 if task is TaskType.CEILING else -1.0])
    angle = math.acos(max(-1.0, min(1.0, float(x_axis @ wanted))))
    if angle > ORIENTATION_SLACK:
        direction = "up (+z)" if task is TaskType.CEILING else "down (-z)"
        raise InfeasibleGoalError(
            f"{task.name.lower()} target: ee_link x must point {direction}, it is {math.degrees(angle):.1f} deg off"
        )


def check_angle_adjustment(angle_adjustment: np.ndarray) -> np.ndarray:
    """The commanded adjustment as a rotation vector [rad]; refuse one that is not finite
    or turns by half a turn or more (the adjust phase turns the short way)."""
    adjustment = np.asarray(angle_adjustment, dtype=float).reshape(3)
    if not np.all(np.isfinite(adjustment)):
        raise InfeasibleGoalError(f"angle adjustment {adjustment.tolist()} is not finite")
    if float(np.linalg.norm(adjustment)) >= math.pi:
        raise InfeasibleGoalError(
            f"angle adjustment of {math.degrees(float(np.linalg.norm(adjustment))):.1f} deg: it must be below 180 deg"
        )
    return adjustment


def build_installation_phases(
    task: TaskType,
    t0: float,
    start_position: np.ndarray,
    start_rotation: np.ndarray,
    target_position: np.ndarray,
    target_rotation: np.ndarray,
    panel_mass: float,
    config: TaskConfig,
    angle_adjustment: np.ndarray | None = None,
) -> EndEffectorPlan:
    """The phases from the current ee_link pose to the released, retracted panel: eight,
    or nine with an `angle_adjustment` (odom rotation vector [rad]) turned while walking
    at the approach standoff."""
    check_task_target(task, target_rotation)
    target_position = np.asarray(target_position, dtype=float)
    target_rotation = np.asarray(target_rotation, dtype=float)
    adjustment = np.zeros(3) if angle_adjustment is None else check_angle_adjustment(angle_adjustment)
    x_target = target_rotation[:, 0]
    lift = np.asarray(start_position) + np.array([0.0, 0.0, config.lift_height])
    approach = target_position - config.approach_standoff * x_target
    dock_start = target_position - config.dock_standoff * x_target
    retract = target_position - config.retract_distance * x_target
    adjusting = bool(np.any(adjustment != 0.0))
    before_adjustment = pin.exp3(-adjustment) @ target_rotation
    waypoints = [
        # name, end position, end rotation, suction, payload at the start, payload at the end
        ("pick", start_position, start_rotation, True, panel_mass, None),
        ("lift", lift, start_rotation, True, panel_mass, None),
        ("approach", approach, before_adjustment, True, panel_mass, None),
        *([("adjust", approach, target_rotation, True, panel_mass, None)] if adjusting else []),
        ("align", dock_start, target_rotation, True, panel_mass, None),
        ("dock", target_position, target_rotation, True, panel_mass, None),
        ("transfer", target_position, target_rotation, True, panel_mass, 0.0),
        ("release", target_position, target_rotation, True, 0.0, None),  # on the cup until the gate lets go
        ("retract", retract, target_rotation, False, 0.0, None),
    ]
    phases = []
    t = t0
    position, rotation = np.asarray(start_position, dtype=float), np.asarray(start_rotation, dtype=float)
    for name, end_position, end_rotation, suction, payload, payload_end in waypoints:
        spec = config.phases[name]
        segment = PoseSegment.rest_to_rest(t, spec.duration, position, rotation, end_position, end_rotation)
        phases.append(
            Phase(
                name,
                segment,
                suction,
                payload,
                spec.position_tolerance,
                spec.orientation_tolerance,
                spec.timeout,
                payload_end,
            )
        )
        t += spec.duration
        position, rotation = np.asarray(end_position, dtype=float), np.asarray(end_rotation, dtype=float)
    return EndEffectorPlan(phases)
