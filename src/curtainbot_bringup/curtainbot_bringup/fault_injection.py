"""A scenario's `fault:` section: what goes wrong, when, and how long the run watches after.

    fault: {phase: dock, after: 0.5, action: kill_wbc, observe: 10.0}

`after` [s] of sim time into `phase` (as the goal's feedback reports it), `action` is done
once; the run then observes `observe` [s] of sim time and ends. Plain data (no ROS): the
operator injects it, scenario_metrics judges the window after it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from curtainbot_bringup.exceptions import ScenarioError

# The planner's installation phases (config/planner.yaml task.phases), as the feedback names them.
PHASES = ("pick", "lift", "approach", "adjust", "align", "dock", "release", "retract")
# kill_*: SIGKILL to that process of the graph; estop: the driver's `estop` (std_srvs/Trigger);
# vacuum_leak: the simulation's `/sim/vacuum_leak` (std_srvs/SetBool, data true).
ACTIONS = ("kill_wbc", "kill_planner", "estop", "vacuum_leak")
KEYS = ("phase", "after", "action", "observe")
DEFAULT_OBSERVE = 10.0  # [s] of sim time: issue 13's "over 10 s after the fault"


@dataclass(frozen=True)
class Fault:
    phase: str
    after: float  # [s] sim time into the phase
    action: str
    observe: float = DEFAULT_OBSERVE  # [s] sim time after the fault

    @property
    def killed_process(self) -> str | None:
        """The graph process this fault kills, if any."""
        return self.action.removeprefix("kill_") if self.action.startswith("kill_") else None


def _seconds(raw: Mapping, key: str, where: str, default: float | None, positive: bool) -> float:
    if key not in raw:
        if default is None:
            raise ScenarioError(f"{where}.{key}: missing (seconds of sim time)")
        return default
    value = raw[key]
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ScenarioError(f"{where}.{key}: {value!r} is not a finite number of seconds")
    if value < 0.0 or (positive and value == 0.0):
        raise ScenarioError(f"{where}.{key}: {value!r} must be {'positive' if positive else 'at least 0'}")
    return float(value)


def parse_fault(raw: object, where: str) -> Fault | None:
    """The `fault:` section of scenario `where` (None when there is none); ScenarioError
    naming the key and the valid choices otherwise."""
    if raw is None:
        return None
    if not isinstance(raw, Mapping):
        raise ScenarioError(f"{where}: expected a mapping with {', '.join(KEYS)}, got {raw!r}")
    unknown = sorted(set(raw) - set(KEYS))
    if unknown:
        raise ScenarioError(f"{where}: unknown key(s) {unknown} (keys: {', '.join(KEYS)})")
    phase, action = raw.get("phase"), raw.get("action")
    if phase not in PHASES:
        raise ScenarioError(f"{where}.phase: {phase!r} is not one of {', '.join(PHASES)}")
    if action not in ACTIONS:
        raise ScenarioError(f"{where}.action: {action!r} is not one of {', '.join(ACTIONS)}")
    after = _seconds(raw, "after", where, None, positive=False)
    observe = _seconds(raw, "observe", where, DEFAULT_OBSERVE, positive=True)
    return Fault(phase, after, action, observe)
