"""Foothold selection from the commanded trunk motion.

Each leg has a nominal foothold fixed to the trunk's heading frame (base_link yawed, not
rolled or pitched): the point `foothold_radius` out along the leg's mounting direction,
on the ground. A swing that touches down at t_touch aims at the nominal foothold of the
trunk pose planned for the middle of the coming stance, t_touch + stance / 2 (clamped to
the end of the trunk motion). The foot then moves relative to the trunk symmetrically
about its nominal point during stance (the Raibert neutral point), which halves the reach
a stride needs, and every step of a turn or a walk is re-planned from the trunk plan.
"""

from __future__ import annotations

import numpy as np

from curtainbot_model.config import RobotConfig
from curtainbot_planner.rotations import rotation_z


def nominal_footholds_in_heading_frame(robot: RobotConfig, foothold_radius: float, ground_to_foot: float) -> np.ndarray:
    """(6, 3): nominal foot-frame positions [m] relative to base_link's ground point, in the
    heading frame; z is the foot frame's height above the ground (the contact sphere's radius)."""
    rows = []
    for spec in robot.legs:
        direction = np.array([np.cos(spec.mount_yaw), np.sin(spec.mount_yaw), 0.0])
        xy = np.asarray(spec.mount_xyz) + foothold_radius * direction
        rows.append([xy[0], xy[1], ground_to_foot])
    return np.array(rows)


def footholds_in_world(nominal_in_heading: np.ndarray, xy: np.ndarray, yaw: float, ground_height: float) -> np.ndarray:
    """(6, 3) nominal footholds [m] in odom for a trunk at planar pose (xy, yaw)."""
    rotated = nominal_in_heading @ rotation_z(yaw).T
    rotated[:, 0] += xy[0]
    rotated[:, 1] += xy[1]
    rotated[:, 2] += ground_height
    return rotated


def foothold_radius_max(nominal_in_heading: np.ndarray) -> float:
    """Largest horizontal distance [m] of a nominal foothold from base_link."""
    return float(np.max(np.linalg.norm(nominal_in_heading[:, :2], axis=1)))
