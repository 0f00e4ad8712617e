"""A fault scenario's metrics: what the machine did in the `observe` window after the fault.

Plain functions of a read bag (a mapping topic -> recording with stamp(), field(),
messages; `get` gives None for a topic not recorded) and the fault's sim time; a metric of
a topic that was not recorded is nan, which fails its bound. Ground truth from the
simulation's /sim/* topics, the driver's own account from /driver_status.
"""

from __future__ import annotations

import math

import numpy as np

PANEL = "/sim/panel_pose"
EE = "/sim/ee_pose"
BASE = "/base_state"
FEET = "/sim/foot_positions"
FOOT_TARGETS = "/swing_foot_targets"
DRIVER_STATUS = "/driver_status"
KIND_VACUUM_LOST = 12  # curtainbot_msgs/Fault.KIND_VACUUM_LOST (a test keeps them equal)
# [s] sim time the driver may still be active after the fault: its watchdog's HOLD came
# 28 ms after a killed WBC and the e-stop's FAULT 4 ms after the call (issue 13).
FAULT_REACTION = 0.1


def _xyz(topic, prefix: str) -> np.ndarray:
    return np.stack([topic.field(f"{prefix}.{axis}") for axis in "xyz"], axis=-1)


def _at_or_before(times: np.ndarray, t: float) -> int:
    return int(np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 1))


def _window(times: np.ndarray, start: float, end: float) -> np.ndarray:
    return (times >= start) & (times <= end)


def max_panel_drop(bag, start: float, end: float) -> float:
    """[m] how far the panel (ground truth) fell below its height at the fault."""
    panel = bag.get(PANEL)
    if panel is None or not len(panel.stamp()):
        return math.nan
    t, z = panel.stamp(), panel.field("pose.position.z")
    inside = _window(t, start, end)
    return float(max(0.0, z[_at_or_before(t, start)] - z[inside].min())) if inside.any() else math.nan


def max_panel_offset_from_ee(bag, start: float, end: float) -> float:
    """[m] largest change of the panel's position relative to ee_link (the suction face)
    from the fault on: a panel held by the cup moves with it, a slipping one does not."""
    panel, ee = bag.get(PANEL), bag.get(EE)
    if panel is None or ee is None or not len(panel.stamp()) or not len(ee.stamp()):
        return math.nan
    t = panel.stamp()
    ee_index = np.clip(np.searchsorted(ee.stamp(), t, side="right") - 1, 0, len(ee.stamp()) - 1)
    offset = _xyz(panel, "pose.position") - _xyz(ee, "pose.position")[ee_index]
    inside = _window(t, start, end)
    if not inside.any():
        return math.nan
    return float(np.linalg.norm(offset[inside] - offset[_at_or_before(t, start)], axis=1).max())


def max_base_motion(bag, start: float, end: float) -> float:
    """[m] largest distance of base_link from where it was at the fault."""
    base = bag.get(BASE)
    if base is None or not len(base.stamp()):
        return math.nan
    t, p = base.stamp(), _xyz(base, "pose.pose.position")
    inside = _window(t, start, end)
    return float(np.linalg.norm(p[inside] - p[_at_or_before(t, start)], axis=1).max()) if inside.any() else math.nan


def max_stance_foot_slide(bag, start: float, end: float, foot_radius: float) -> float:
    """[m] largest horizontal travel, after the fault, of the material point of each foot
    that was in contact (the planner's last contact flags before the fault) and touched the
    ground then: a rolling sphere moves its centre, not that point."""
    from curtainbot_bringup.scenario_metrics import _rotations

    targets, feet = bag.get(FOOT_TARGETS), bag.get(FEET)
    if targets is None or feet is None or not len(targets.stamp()) or not len(feet.stamp()):
        return math.nan
    last = targets.messages[_at_or_before(targets.stamp(), start)]
    stance = [leg for leg, foot in enumerate(last.feet) if foot.in_contact]
    t = feet.stamp()
    inside = np.flatnonzero(_window(t, start, end))
    if not stance or inside.size == 0:
        return math.nan
    first = _at_or_before(t, start)
    samples = np.concatenate(([first], inside[inside != first]))
    worst = 0.0
    for leg in stance:
        poses = [feet.messages[k].poses[leg] for k in samples]
        centres = np.array([[p.position.x, p.position.y, p.position.z] for p in poses])
        q = np.array([[p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z] for p in poses])
        rotations = _rotations(q)
        below = rotations[0].T @ np.array([0.0, 0.0, -foot_radius])  # the touching point, in the foot
        path = centres + rotations @ below
        worst = max(worst, float(np.linalg.norm((path - path[0])[:, :2], axis=1).max()))
    return worst


def _driver_active(bag, start: float, end: float) -> tuple[np.ndarray, np.ndarray] | None:
    status = bag.get(DRIVER_STATUS)
    if status is None or not len(status.stamp()):
        return None
    t = status.stamp()
    inside = _window(t, start, end)
    return t[inside], np.asarray(status.field("active"), dtype=bool)[inside]


def driver_reactivations(bag, start: float, end: float) -> float:
    """How often the driver went from not active back to active after the fault (an
    operator's enable is the only way back; the run gives none)."""
    active = _driver_active(bag, start, end)
    if active is None:
        return math.nan
    flags = active[1].astype(int)
    return float(np.count_nonzero(np.diff(flags) == 1))


def driver_active_time(bag, start: float, end: float) -> float:
    """[s] sim time the driver reported itself active from FAULT_REACTION after the fault."""
    active = _driver_active(bag, start + FAULT_REACTION, end)
    if active is None:
        return math.nan
    t, flags = active
    if t.size == 0:
        return math.nan
    durations = np.diff(np.append(t, end))
    return float(durations[flags].sum())


def vacuum_fault_latency(bag, start: float) -> float:
    """[s] from the leak to the first driver_status with a VACUUM_LOST fault (nan: never)."""
    status = bag.get(DRIVER_STATUS)
    if status is None:
        return math.nan
    for stamp, message in zip(status.stamp(), status.messages, strict=True):
        if stamp >= start and any(f.kind == KIND_VACUUM_LOST for f in message.faults):
            return float(stamp - start)
    return math.nan
