"""The vacuum gripper, driver side: the suction command out, the vacuum feedback supervised.

PC_Gripper goes out every `gripper_period` and at once on a change, on the channel that
carries the manipulator's cylinders (derived from the layout). The driver sends OFF only
on a granted release: e-stop, faults, HOLD, disable and shutdown leave the command as it
is (and the controller's fail-safe keeps the suction on). Until the first request nothing
is sent, unless the controller reports the suction on: then ON, so a restarted driver takes
a holding gripper over as it finds it. Faults: VACUUM_LOST (the controller's vacuum_alarm, or the
vacuum below `vacuum_hold_threshold` with the suction commanded on and the panel present,
once the vacuum has built up) and GRIPPER_FEEDBACK (MC_Gripper missing or stale).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from curtainbot_hydraulics.driver_config import DriverConfig
from curtainbot_hydraulics.driver_state_machine import DriverState
from curtainbot_hydraulics.faults import GRIPPER_SOURCE, FaultKind
from curtainbot_hydraulics.protocol import SuctionCommand
from curtainbot_hydraulics.setpoint_scheduler import OutFrame


@dataclass(frozen=True)
class GripperStatus:
    suction_commanded: bool
    suction_on: bool
    vacuum: float  # [Pa] below ambient
    hold_threshold: float  # [Pa]
    panel_present: bool
    holding: bool
    feedback_age: float  # [s]; inf: never received


@dataclass(frozen=True)
class SuctionResult:
    ok: bool
    reason: str


Encode = Callable[[int, str, dict[str, float]], OutFrame]
RaiseFault = Callable[[FaultKind, str, str, float], None]


class GripperDriver:
    def __init__(self, channel: int, config: DriverConfig, encode: Encode, raise_fault: RaiseFault, now: float) -> None:
        self.channel = channel
        self.config = config
        self.encode = encode
        self.raise_fault = raise_fault
        self.commanded: bool | None = None  # None: no request yet and no feedback (nothing sent)
        self.requested = False  # an operator request set the command (else it mirrors the feedback)
        self.next_frame = now
        self.changed = False
        self.suction_on = False
        self.vacuum = 0.0
        self.panel_present = False
        self.vacuum_alarm = False
        self.feedback_time: float | None = None
        self.counter = -1
        self.repeats = 0
        self.hold_since: float | None = None  # suction commanded on with the panel present since
        self.vacuum_built = False  # the vacuum reached the threshold in this hold (or had time to)
        self.frames = 0

    # Feedback ----------------------------------------------------------------------------
    def handle_feedback(self, s: dict[str, float], counter: int, now: float) -> None:
        if counter == self.counter:
            self.repeats += 1
            if self.repeats >= self.config.stale_feedback_frames:
                self.raise_fault(
                    FaultKind.GRIPPER_FEEDBACK,
                    GRIPPER_SOURCE,
                    f"MC_Gripper counter stuck at {counter} for {self.repeats} frames",
                    now,
                )
            return
        self.counter, self.repeats = counter, 0
        self.feedback_time = now
        self.frames += 1
        self.vacuum = float(s["vacuum"])
        self.suction_on = bool(s["suction_on"])
        self.panel_present = bool(s["panel_present"])
        self.vacuum_alarm = bool(s["vacuum_alarm"])
        if self.commanded is None and self.suction_on:
            self._set(True)  # take a holding gripper over as it is (never OFF without a release)
        self._check_vacuum(now)

    def _check_vacuum(self, now: float) -> None:
        threshold = self.config.vacuum_hold_threshold
        if not (self.commanded and self.panel_present):
            self.hold_since, self.vacuum_built = None, False
            return
        if self.hold_since is None:
            self.hold_since = now
        if self.vacuum >= threshold or now - self.hold_since >= self.config.vacuum_build_time:
            self.vacuum_built = True
        if self.vacuum_alarm:
            detail = f"controller vacuum alarm: vacuum {self.vacuum:.0f} Pa"
        elif self.vacuum_built and self.vacuum < threshold:
            detail = f"vacuum {self.vacuum:.0f} Pa below vacuum_hold_threshold {threshold:.0f} Pa"
        else:
            return
        detail += " with the suction on and the panel present"
        self.raise_fault(FaultKind.VACUUM_LOST, GRIPPER_SOURCE, detail, now)

    def supervise(self, now: float, controller_since: float) -> None:
        """Feedback missing for feedback_timeout, or never heard within feedback_timeout of its
        controller's first heartbeat (a silent controller is the channel's fault, not the gripper's)."""
        if self.feedback_time is None:
            if now - controller_since > self.config.feedback_timeout:
                self.raise_fault(
                    FaultKind.GRIPPER_FEEDBACK,
                    GRIPPER_SOURCE,
                    f"no MC_Gripper within feedback_timeout {self.config.feedback_timeout} s of the controller's "
                    "first heartbeat",
                    now,
                )
        elif now - self.feedback_time > self.config.feedback_timeout:
            self.raise_fault(
                FaultKind.GRIPPER_FEEDBACK,
                GRIPPER_SOURCE,
                f"MC_Gripper missing for {now - self.feedback_time:.3f} s (feedback_timeout "
                f"{self.config.feedback_timeout} s)",
                now,
            )

    # Commands ----------------------------------------------------------------------------
    def request(self, on: bool, state: DriverState, active: bool, axes_active: bool, now: float) -> SuctionResult:
        """Suction on: granted unless DISABLED or without gripper feedback. Off (release): only while
        ENABLED and ACTIVE (following joint_commands), refused otherwise with the reason: a machine
        that holds (watchdog, e-stop, fault) never lets go of its panel. And only once the axes of
        the gripper's channel report ACTIVE (`axes_active`): the controller refuses an OFF before,
        and a refused OFF stays refused, so granting it would report a release that never happens."""
        if self.feedback_time is None or now - self.feedback_time > self.config.feedback_timeout:
            return SuctionResult(False, "refused: no gripper feedback (MC_Gripper)")
        if on:
            if state == DriverState.DISABLED:
                return SuctionResult(False, "refused: the driver is DISABLED; enable first")
            self.requested = True
            self._set(True)
            return SuctionResult(True, "suction on")
        if state != DriverState.ENABLED or not active:
            label = "ENABLED/HOLD" if state == DriverState.ENABLED else state.name
            return SuctionResult(False, f"release refused: the driver is {label}, not ENABLED/ACTIVE")
        if not axes_active:
            return SuctionResult(False, "release refused: the gripper channel's axes do not report ACTIVE yet")
        self.requested = True
        self._set(False)
        return SuctionResult(True, "suction off: release")

    def _set(self, on: bool) -> None:
        if self.commanded != on:
            self.commanded = on
            self.changed = True

    def frames_due(self, now: float) -> list[OutFrame]:
        """PC_Gripper every gripper_period and at once on a change (nothing before a command exists)."""
        if self.commanded is None or not (self.changed or now >= self.next_frame):
            return []
        self.changed = False
        self.next_frame = max(self.next_frame + self.config.gripper_period, now)
        command = SuctionCommand.ON if self.commanded else SuctionCommand.OFF
        return [self.encode(self.channel, "PC_Gripper", {"suction": float(command)})]

    # Status ------------------------------------------------------------------------------
    def status(self, now: float) -> GripperStatus:
        holding = self.suction_on and self.panel_present and self.vacuum >= self.config.vacuum_hold_threshold
        age = now - self.feedback_time if self.feedback_time is not None else math.inf
        return GripperStatus(
            bool(self.commanded),
            self.suction_on,
            self.vacuum,
            self.config.vacuum_hold_threshold,
            self.panel_present,
            holding,
            age,
        )
