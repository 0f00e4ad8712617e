"""The driver's safety state machine (pure: time is passed in, from a steady clock).

CiA 408 device states as the PC requests them (DeviceCommand), with the resume rule:

    DISABLED --enable--> ENABLING --all axes in HOLD--> ENABLED/HOLD (armed)
    ENABLED/HOLD (armed) --fresh commands near the measured position--> ENABLED/ACTIVE
    ENABLED/ACTIVE --watchdog: no fresh command--> ENABLED/HOLD (enable_required)
    ENABLED/HOLD (enable_required) --enable--> ENABLED/HOLD (armed)
    ENABLING / ENABLED --hold (the node deactivated)--> ENABLED/HOLD (enable_required)
    ENABLING / ENABLED --disable--> STOPPING --stopping_time--> DISABLED
    any --fault--> FAULT (latched)          any --e-stop--> ESTOP (latched)
    FAULT / ESTOP --reset--> DISABLED       (then enable again: HOLD first, never straight to motion)

Nothing resumes by itself: after a watchdog HOLD only an operator enable re-arms the
activation; fresh commands alone never bring the driver back to ACTIVE.

The device command sent to the controller follows the state: DISABLE in DISABLED and
ESTOP, HOLD in ENABLING, STOPPING, FAULT and ENABLED/HOLD, ACTIVE only in ENABLED/ACTIVE,
the only state in which motion set-points are sent. In FAULT the PC keeps commanding HOLD:
on a machine that carries a panel the controller's closed-loop hold is the safe reaction to
a communication fault; the e-stop is the controller's own fail-safe (valves blocked).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum, IntEnum

from curtainbot_hydraulics.faults import Fault, FaultKind
from curtainbot_hydraulics.protocol import DeviceCommand


class DriverState(IntEnum):
    """Same values as curtainbot_msgs/DriverStatus STATE_*."""

    DISABLED = 0
    ENABLING = 1
    ENABLED = 2
    STOPPING = 3
    FAULT = 4
    ESTOP = 5


class Cause(Enum):
    """Why a transition happened (typed, so no caller reads the reason text)."""

    REQUEST = "request"  # an operator request that changed nothing or was refused
    ENABLE = "enable"
    RESUME_ARMED = "resume armed"  # enable in ENABLED/HOLD after a watchdog HOLD
    DISABLE = "disable"
    ESTOP = "estop"
    RESET = "reset"
    FAULT = "fault"
    HOLDING = "holding"  # ENABLING -> ENABLED/HOLD
    ACTIVATED = "activated"  # ENABLED/HOLD -> ENABLED/ACTIVE
    WATCHDOG = "watchdog"  # ENABLED/ACTIVE -> ENABLED/HOLD
    HOLD = "hold"  # requested: ENABLED -> ENABLED/HOLD (enable_required)
    STOPPED = "stopped"  # STOPPING -> DISABLED


@dataclass(frozen=True)
class Transition:
    ok: bool
    reason: str
    from_state: DriverState
    to_state: DriverState
    cause: Cause = Cause.REQUEST
    from_active: bool = False
    to_active: bool = False

    @property
    def changed(self) -> bool:
        return self.from_state != self.to_state or self.from_active != self.to_active


@dataclass
class DriverStateMachine:
    enable_timeout: float
    stopping_time: float
    state: DriverState = DriverState.DISABLED
    holding: bool = True  # within ENABLED: HOLD (True) or ACTIVE (False)
    armed: bool = False  # an operator enable allows the next HOLD -> ACTIVE
    faults: list[Fault] = field(default_factory=list)  # latched, oldest first, one per (kind, source)
    entered_at: float = 0.0
    changes: int = 0  # number of state changes (the node publishes status on change)

    # Requests (services) -----------------------------------------------------------------
    def request_enable(self, now: float) -> Transition:
        if self.state in (DriverState.FAULT, DriverState.ESTOP):
            latched = "; ".join(f.describe() for f in self.faults)
            return self._refuse(f"refused: {self.state.name} is latched ({latched}); reset first")
        if self.state == DriverState.ENABLED and self.holding and not self.armed:
            before = self._snapshot()
            self.armed = True
            self.changes += 1
            reason = "resume armed: fresh commands near the measured position activate"
            return self._result(before, True, reason, Cause.RESUME_ARMED)
        if self.state in (DriverState.ENABLING, DriverState.ENABLED):
            return self._refuse(f"already {self.label}", ok=True)
        before = self._snapshot()
        self._enter(DriverState.ENABLING, now)
        self.armed = True
        return self._result(before, True, "enabling: axes to HOLD", Cause.ENABLE)

    def request_disable(self, now: float) -> Transition:
        if self.state in (DriverState.ENABLING, DriverState.ENABLED):
            before = self._snapshot()
            self._enter(DriverState.STOPPING, now)
            return self._result(before, True, "stopping: HOLD, then DISABLE", Cause.DISABLE)
        return self._refuse(f"nothing to disable in {self.state.name}", ok=True)

    def request_hold(self, now: float) -> Transition:
        """HOLD and disarmed (the loads stay carried; resuming needs an enable), from ENABLING / ENABLED."""
        if self.state not in (DriverState.ENABLING, DriverState.ENABLED):
            return self._refuse(f"nothing to hold in {self.state.name}", ok=True)
        if self.state == DriverState.ENABLED and self.holding and not self.armed:
            return self._refuse("already holding", ok=True)
        before = self._snapshot()
        self.holding = True
        self.armed = False
        self.changes += 1
        return self._result(before, True, "holding on request; enable to resume", Cause.HOLD)

    def request_estop(self, fault: Fault, now: float) -> Transition:
        before = self._snapshot()
        if all(f.key != fault.key for f in self.faults):
            self.faults.append(fault)
        if self.state != DriverState.ESTOP:
            self._enter(DriverState.ESTOP, now)
        return self._result(before, True, "e-stop", Cause.ESTOP)

    def request_reset(self, now: float) -> Transition:
        if self.state not in (DriverState.FAULT, DriverState.ESTOP):
            return self._refuse(f"no fault to reset in {self.state.name}", ok=True)
        before = self._snapshot()
        cleared = "; ".join(f.describe() for f in self.faults)
        self.faults.clear()
        self._enter(DriverState.DISABLED, now)
        return self._result(before, True, f"reset ({cleared}): DISABLED; enable to go to HOLD", Cause.RESET)

    # Events --------------------------------------------------------------------------------
    def raise_fault(self, fault: Fault, now: float) -> bool:
        """Latch a fault; True only when no fault of its (kind, source) is latched yet."""
        if any(f.key == fault.key for f in self.faults):
            return False
        self.faults.append(fault)
        if self.state != DriverState.ESTOP:
            self._enter(DriverState.FAULT, now)
        return True

    def update(self, now: float, axes_holding: bool, commands_fresh: bool, activation_ok: bool) -> Transition | None:
        """Advance timed transitions; the transition when one happened."""
        before = self._snapshot()
        if self.state == DriverState.ENABLING:
            if axes_holding:
                self._enter(DriverState.ENABLED, now)
                return self._result(before, True, "enabled: holding", Cause.HOLDING)
            if now - self.entered_at > self.enable_timeout:
                fault = Fault(
                    FaultKind.ENABLE_TIMEOUT,
                    "driver",
                    f"axes did not reach HOLD within enable_timeout {self.enable_timeout} s",
                    now,
                )
                self.raise_fault(fault, now)
                return self._result(before, False, fault.describe(), Cause.FAULT)
        elif self.state == DriverState.ENABLED:
            if self.holding and self.armed and commands_fresh and activation_ok:
                self.holding = False
                self.changes += 1
                return self._result(before, True, "active: following joint_commands", Cause.ACTIVATED)
            if not self.holding and not commands_fresh:
                self.holding = True
                self.armed = False
                self.changes += 1
                return self._result(
                    before, True, "watchdog: no fresh joint_commands, holding; enable to resume", Cause.WATCHDOG
                )
        elif self.state == DriverState.STOPPING and now - self.entered_at >= self.stopping_time:
            self._enter(DriverState.DISABLED, now)
            return self._result(before, True, "disabled", Cause.STOPPED)
        return None

    # Outputs -------------------------------------------------------------------------------
    @property
    def active(self) -> bool:
        return self.state == DriverState.ENABLED and not self.holding

    @property
    def enable_required(self) -> bool:
        """True when motion resumes only after an operator enable (and a reset first when latched)."""
        if self.state == DriverState.ENABLING:
            return False
        if self.state == DriverState.ENABLED:
            return self.holding and not self.armed
        return True

    @property
    def wants_activation(self) -> bool:
        """ENABLED/HOLD and armed: the activation check runs (and may be refused)."""
        return self.state == DriverState.ENABLED and self.holding and self.armed

    @property
    def device_command(self) -> DeviceCommand:
        if self.active:
            return DeviceCommand.ACTIVE
        if self.state in (DriverState.DISABLED, DriverState.ESTOP):
            return DeviceCommand.DISABLE
        return DeviceCommand.HOLD

    @property
    def sends_setpoints(self) -> bool:
        return self.active

    @property
    def label(self) -> str:
        if self.state == DriverState.ENABLED:
            return "ENABLED/HOLD" if self.holding else "ENABLED/ACTIVE"
        return self.state.name

    def _snapshot(self) -> tuple[DriverState, bool]:
        return self.state, self.active

    def _result(self, before: tuple[DriverState, bool], ok: bool, reason: str, cause: Cause) -> Transition:
        return Transition(ok, reason, before[0], self.state, cause, before[1], self.active)

    def _refuse(self, reason: str, ok: bool = False) -> Transition:
        return Transition(ok, reason, self.state, self.state, Cause.REQUEST, self.active, self.active)

    def _enter(self, state: DriverState, now: float) -> None:
        self.state = state
        self.entered_at = now
        self.holding = True
        if state not in (DriverState.ENABLING, DriverState.ENABLED):
            self.armed = False
        self.changes += 1
