"""The driver's safety state machine (pure: time is passed in, from a steady clock).

    DISABLED --enable--> ENABLING --all axes in HOLD--> ENABLED (holding)
    ENABLED (holding) --fresh commands near the measured position--> ENABLED (active)
    ENABLED (active) --watchdog: no fresh command--> ENABLED (holding)
    ENABLING / ENABLED --disable--> STOPPING --stopping_time--> DISABLED
    any --fault--> FAULT (latched)          any --e-stop--> ESTOP (latched)
    FAULT / ESTOP --reset--> DISABLED       (then enable again: HOLD first, never straight to motion)

The device command sent to the controller follows the state: DISABLE in DISABLED, HOLD
in ENABLING, STOPPING, FAULT and ENABLED (holding), ACTIVE only in ENABLED (active), the
only state in which motion set-points are sent. In FAULT the PC keeps commanding HOLD: on
a machine that carries a panel the controller's closed-loop hold is the safe reaction to
a communication fault; the e-stop is the controller's own fail-safe (valves blocked).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum

from curtainbot_hydraulics.protocol import DeviceCommand


class DriverState(IntEnum):
    DISABLED = 0
    ENABLING = 1
    ENABLED = 2
    STOPPING = 3
    FAULT = 4
    ESTOP = 5


@dataclass
class Transition:
    ok: bool
    message: str


@dataclass
class DriverStateMachine:
    enable_timeout: float
    stopping_time: float
    state: DriverState = DriverState.DISABLED
    holding: bool = True  # within ENABLED: HOLD (True) or ACTIVE (False)
    faults: list[str] = field(default_factory=list)  # latched fault reasons, oldest first
    entered_at: float = 0.0
    changes: int = 0  # number of state changes (the node publishes diagnostics on change)

    # Requests (services) -----------------------------------------------------------------
    def request_enable(self, now: float) -> Transition:
        if self.state in (DriverState.FAULT, DriverState.ESTOP):
            return Transition(False, f"refused: {self.state.name} is latched ({'; '.join(self.faults)}); reset first")
        if self.state in (DriverState.ENABLING, DriverState.ENABLED):
            return Transition(True, f"already {self.state.name}")
        self._enter(DriverState.ENABLING, now)
        self.holding = True
        return Transition(True, "enabling: axes to HOLD")

    def request_disable(self, now: float) -> Transition:
        if self.state in (DriverState.ENABLING, DriverState.ENABLED):
            self._enter(DriverState.STOPPING, now)
            self.holding = True
            return Transition(True, "stopping: HOLD, then DISABLE")
        return Transition(True, f"nothing to disable in {self.state.name}")

    def request_estop(self, now: float, reason: str = "e-stop requested") -> Transition:
        if self.state != DriverState.ESTOP:
            self.faults.append(reason)
            self._enter(DriverState.ESTOP, now)
        self.holding = True
        return Transition(True, "e-stop")

    def request_reset(self, now: float) -> Transition:
        if self.state not in (DriverState.FAULT, DriverState.ESTOP):
            return Transition(True, f"no fault to reset in {self.state.name}")
        cleared = "; ".join(self.faults)
        self.faults.clear()
        self._enter(DriverState.DISABLED, now)
        self.holding = True
        return Transition(True, f"reset ({cleared}): DISABLED; enable to go to HOLD")

    # Events --------------------------------------------------------------------------------
    def raise_fault(self, reason: str, now: float) -> bool:
        """Latch a fault; True when it is new (not already latched)."""
        if reason in self.faults:
            return False
        self.faults.append(reason)
        if self.state != DriverState.ESTOP:
            self._enter(DriverState.FAULT, now)
        self.holding = True
        return True

    def update(self, now: float, axes_holding: bool, commands_fresh: bool, activation_ok: bool) -> str | None:
        """Advance timed transitions; returns a message when something noteworthy happened."""
        if self.state == DriverState.ENABLING:
            if axes_holding:
                self._enter(DriverState.ENABLED, now)
                self.holding = True
                return "enabled: holding"
            if now - self.entered_at > self.enable_timeout:
                self.raise_fault(f"axes did not reach HOLD within enable_timeout {self.enable_timeout} s", now)
                return self.faults[-1]
        elif self.state == DriverState.ENABLED:
            if self.holding and commands_fresh and activation_ok:
                self.holding = False
                self.changes += 1
                return "active: following joint_commands"
            if not self.holding and not commands_fresh:
                self.holding = True
                self.changes += 1
                return "watchdog: no fresh joint_commands, holding"
        elif self.state == DriverState.STOPPING and now - self.entered_at >= self.stopping_time:
            self._enter(DriverState.DISABLED, now)
            return "disabled"
        return None

    # Outputs -------------------------------------------------------------------------------
    @property
    def device_command(self) -> DeviceCommand:
        if self.state == DriverState.ENABLED and not self.holding:
            return DeviceCommand.ACTIVE
        if self.state in (DriverState.DISABLED, DriverState.ESTOP):
            return DeviceCommand.DISABLE
        return DeviceCommand.HOLD

    @property
    def sends_setpoints(self) -> bool:
        return self.state == DriverState.ENABLED and not self.holding

    @property
    def label(self) -> str:
        if self.state == DriverState.ENABLED:
            return "ENABLED/HOLD" if self.holding else "ENABLED/ACTIVE"
        return self.state.name

    def _enter(self, state: DriverState, now: float) -> None:
        self.state = state
        self.entered_at = now
        self.changes += 1
