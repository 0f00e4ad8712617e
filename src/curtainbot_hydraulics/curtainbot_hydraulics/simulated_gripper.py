"""The vacuum gripper as the motion controller runs it: the valve, the cup's vacuum, the alarm.

The valve is normally open towards the vacuum supply (a vacuum reservoir behind a check
valve): energised it vents the cup, de-energised it connects the cup to the reservoir. So
whatever takes the controller's power or judgement away - a power loss, an e-stop, a
fault, HOLD, a lost PC heartbeat - leaves the suction ON, and the reservoir and the check
valve keep the cup's vacuum while the pump is off (only a leak lowers it then). The
controller therefore obeys PC_Gripper ON always, and OFF (release) only while every axis
of its channel is ACTIVE and the PC heartbeat is alive; a refused OFF stays refused until
the PC has commanded ON again (a release is never carried out later by itself, e.g. after
the axes come back to ACTIVE).

The cup's vacuum is first order: towards the supply vacuum with `pump_down_tau` while the
valve is on and a panel seals the cup, towards ambient with `vent_tau` when the valve vents
or nothing seals it; an injected leak adds a conductance 1/`leak_tau` to ambient.
`vacuum_alarm` (MC_Gripper) is: suction on, panel present, vacuum below `hold_threshold` -
armed once the vacuum first reached the threshold after the seal (or `seal_timeout` after
it), so that a normal pump-down raises no alarm. Plain data in and out, no bus and no ROS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class GripperParameters:
    supply_vacuum: float = 80e3  # [Pa] below ambient, the vacuum reservoir's
    pump_down_tau: float = 0.3  # [s] sealed cup towards the supply vacuum
    vent_tau: float = 0.1  # [s] vented (or unsealed) cup towards ambient
    leak_tau: float = 0.1  # [s] an injected leak: equilibrium 20 kPa, 80 -> 40 kPa in 82 ms
    hold_threshold: float = 40e3  # [Pa] below it (suction on, panel present): vacuum_alarm
    seal_timeout: float = 1.0  # [s] a seal that never reaches the threshold raises the alarm after this


class SimulatedGripper:
    """One vacuum gripper (valve, cup, panel-present switch) of a motion controller."""

    def __init__(self, params: GripperParameters | None = None, suction_on: bool = False) -> None:
        self.p = params or GripperParameters()
        self.suction_on = suction_on  # the valve connects the cup to the vacuum supply
        self.vacuum = 0.0  # [Pa] below ambient
        self.panel_present = False  # the panel seals the cup (set by the plant / the physics)
        self.leak = False
        self.powered = True
        self.release_armed = suction_on  # an OFF may be obeyed (an ON came since the last refusal)
        self.releases_refused = 0
        self._sealed_for = 0.0  # [s] since the panel sealed the cup
        self._alarm_armed = False

    # Commands ------------------------------------------------------------------------------
    def command(self, on: bool, release_allowed: bool) -> bool:
        """PC_Gripper's suction (True: ON). ON is always obeyed; OFF only when `release_allowed`
        (the channel's axes ACTIVE, the PC heartbeat alive) and armed. Returns whether obeyed."""
        if not self.powered:
            return False
        if on:
            self.suction_on = True
            self.release_armed = True
            return True
        if not self.suction_on:
            return True
        if release_allowed and self.release_armed:
            self.suction_on = False
            return True
        if self.release_armed:
            self.releases_refused += 1
        self.release_armed = False
        return False

    def power_loss(self) -> None:
        """The controller loses power: the valve de-energises (suction on), the pump stops."""
        self.powered = False
        self.suction_on = True

    def power_restore(self) -> None:
        """The controller boots: suction stays on (the valve keeps its fail-safe state)."""
        self.powered = True
        self.release_armed = False

    # Physics -------------------------------------------------------------------------------
    def equilibrium_and_tau(self) -> tuple[float, float]:
        """The vacuum [Pa] the cup tends to now and its time constant [s] (leak included)."""
        p = self.p
        sealed = self.panel_present
        rate, drive = 0.0, 0.0  # sum of conductances [1/s], sum of conductance x target vacuum
        if self.suction_on and sealed:
            if self.powered:
                rate, drive = 1.0 / p.pump_down_tau, p.supply_vacuum / p.pump_down_tau
        else:
            rate = 1.0 / p.vent_tau
        if self.leak and sealed:
            rate += 1.0 / p.leak_tau
        if rate == 0.0:
            return self.vacuum, math.inf
        return drive / rate, 1.0 / rate

    def step(self, h: float) -> None:
        """Advance the cup's vacuum by h [s] (exact for inputs constant over h)."""
        target, tau = self.equilibrium_and_tau()
        if math.isfinite(tau):
            self.vacuum = target + (self.vacuum - target) * math.exp(-h / tau)
        if self.panel_present and self.suction_on:
            self._sealed_for += h
            if self.vacuum >= self.p.hold_threshold or self._sealed_for >= self.p.seal_timeout:
                self._alarm_armed = True
        else:
            self._sealed_for = 0.0
            self._alarm_armed = False

    @property
    def vacuum_alarm(self) -> bool:
        """Suction on, a panel on the cup, and the vacuum below the hold threshold (after the pump-down)."""
        return self.suction_on and self.panel_present and self._alarm_armed and self.vacuum < self.p.hold_threshold
