"""Is the machine following the plan? Health from the newest driver and WBC status.

The planner's plan clock may run only while the machine follows it: the hydraulics
driver ENABLED and active (CiA 408 ACTIVE) with no latched fault, and the WBC controlling
(solving for the planner's targets, not holding or in fallback), both reports fresh. The
node fills these plain records from `driver_status` and `wbc_status` with their receive
times; `machine_problem` says, in words, what is wrong ("" when healthy).
"""

from __future__ import annotations

from dataclasses import dataclass

# curtainbot_msgs/DriverStatus.STATE_* and WbcStatus.MODE_* (a node test keeps them equal)
DRIVER_STATES = {0: "DISABLED", 1: "ENABLING", 2: "ENABLED", 3: "STOPPING", 4: "FAULT", 5: "ESTOP"}
DRIVER_ENABLED = 2
WBC_MODES = {0: "CONTROLLING", 1: "HOLDING", 2: "FALLBACK"}
WBC_CONTROLLING = 0


@dataclass(frozen=True)
class GripperReport:
    """The vacuum gripper as the driver reports it (curtainbot_msgs/GripperState)."""

    suction_on: bool = False  # the controller's valve state
    holding: bool = False  # suction on, panel present, vacuum above the hold threshold
    panel_present: bool = False
    vacuum: float = 0.0  # [Pa] below ambient


@dataclass(frozen=True)
class DriverReport:
    state: int  # DriverStatus.STATE_*
    active: bool
    faults: tuple[tuple[str, str], ...]  # latched (kind's name, source), e.g. ("VACUUM_LOST", "gripper")
    gripper: GripperReport
    received: float  # [s] node clock


@dataclass(frozen=True)
class WbcReport:
    mode: int  # WbcStatus.MODE_*
    received: float  # [s] node clock


def machine_problem(driver: DriverReport | None, wbc: WbcReport | None, now: float, status_timeout: float) -> str:
    """Why the machine is not following the plan, or "" when it is."""
    problems = []
    if driver is None:
        problems.append("no driver_status")
    elif now - driver.received > status_timeout:
        problems.append(f"driver_status stale ({now - driver.received:.2f} s old)")
    else:
        if driver.state != DRIVER_ENABLED or not driver.active:
            state = DRIVER_STATES.get(driver.state, f"state {driver.state}")
            problems.append(f"driver {state}{'' if driver.active else ', not active'}")
        if driver.faults:
            problems.append("driver fault " + ", ".join(f"{kind} from {source}" for kind, source in driver.faults))
    if wbc is None:
        problems.append("no wbc_status")
    elif now - wbc.received > status_timeout:
        problems.append(f"wbc_status stale ({now - wbc.received:.2f} s old)")
    elif wbc.mode != WBC_CONTROLLING:
        problems.append(f"WBC {WBC_MODES.get(wbc.mode, f'mode {wbc.mode}')}")
    return "; ".join(problems)


def gripper_words(gripper: GripperReport | None) -> str:
    """What the gripper says of the panel, for a goal's result."""
    if gripper is None:
        return "the gripper's state unknown (no fresh driver_status)"
    if gripper.holding:
        return f"the panel held ({gripper.vacuum / 1e3:.0f} kPa)"
    if gripper.panel_present or gripper.suction_on:
        return f"the gripper does NOT hold the panel ({gripper.vacuum / 1e3:.0f} kPa)"
    return "no panel on the cup"
