"""Feedback and heartbeat supervision: decodes the controllers' frames and raises typed faults.

Per cylinder: the latest feedback (extension, velocity, pressures, axis state), its age and
its rolling counter (stuck -> FEEDBACK_STALE, missing -> FEEDBACK_MISSING). Per channel:
the controller's heartbeat (boot timeout, loss, stuck counter) and its state. Faults go to
`raise_fault(kind, source, detail, now)`; the state machine latches one per (kind, source).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable

import numpy as np

from curtainbot_hydraulics.bus_layout import BusLayout
from curtainbot_hydraulics.codec import BatchCodec
from curtainbot_hydraulics.driver_config import DriverConfig
from curtainbot_hydraulics.faults import FaultKind
from curtainbot_hydraulics.protocol import COUNTER_MODULO, FEEDBACK_BASE_ID, AxisState, FaultCode

_HOLD, _ACTIVE, _FAULT = int(AxisState.HOLD), int(AxisState.ACTIVE), int(AxisState.FAULT)  # for numpy comparisons

RaiseFault = Callable[[FaultKind, str, str, float], None]


def fault_name(code: int) -> str:
    try:
        return FaultCode(code).name
    except ValueError:
        return f"0x{code:04x}"


class FeedbackMonitor:
    """The controllers' side as the driver sees it: feedback per cylinder, heartbeat per channel."""

    def __init__(
        self,
        config: DriverConfig,
        cylinder_names: tuple[str, ...],
        layout: BusLayout,
        feedback_codec: BatchCodec,
        channel_stats: list[Counter[str]],
        raise_fault: RaiseFault,
        event: Callable[[int, str], None],
        now: float,
    ) -> None:
        self.config = config
        self.cylinder_names = cylinder_names
        self.layout = layout
        self.feedback_codec = feedback_codec
        self.channel_stats = channel_stats
        self.raise_fault = raise_fault
        self.event = event
        n, k = len(cylinder_names), len(layout.channels)
        self.n_cylinders = n
        self.cylinder_channel = np.array([layout.channel_of(i) for i in range(n)])
        self.version = 0  # counts feedback updates
        self.extension = np.full(n, np.nan)
        self.velocity = np.full(n, np.nan)
        self.pressure_a = np.full(n, np.nan)
        self.pressure_b = np.full(n, np.nan)
        self.axis_state = np.full(n, int(AxisState.INIT))
        self.fault_code = np.zeros(n, dtype=int)
        self.valve_command = np.full(n, np.nan)
        self.feedback_time = np.full(n, -math.inf)
        self.feedback_counter = np.full(n, -1)
        self.feedback_repeats = np.zeros(n, dtype=int)
        self.started_at = np.full(k, now)  # bus (re)opened
        self.heartbeat_time: list[float | None] = [None] * k
        self.first_heartbeat_time: list[float | None] = [None] * k
        self.heartbeat_counter = [-1] * k
        self.heartbeat_repeats = [0] * k
        self.controller_state = [int(AxisState.INIT)] * k
        self.supply_pressure = [math.nan] * k
        self.reset_grace_until = -math.inf

    # Frames ------------------------------------------------------------------------------
    def handle_feedback(self, channel: int, i: int, s: dict[str, float], counter: int, now: float) -> None:
        if self.cylinder_channel[i] != channel:
            self.channel_stats[channel]["malformed"] += 1  # feedback of a cylinder that is not on this channel
            return
        last = int(self.feedback_counter[i])
        if last == counter:
            self.feedback_repeats[i] += 1
            if self.feedback_repeats[i] >= self.config.stale_feedback_frames:
                self._stale_feedback(i, counter, now)
            return
        if last >= 0:
            self.channel_stats[channel]["lost_frames"] += (counter - last - 1) % COUNTER_MODULO
        self.feedback_counter[i] = counter
        self.feedback_repeats[i] = 0
        self.feedback_time[i] = now
        self.extension[i] = s["position"]
        self.velocity[i] = s["velocity"]
        self.pressure_a[i] = s["pressure_a"]
        self.pressure_b[i] = s["pressure_b"]
        self.version += 1
        state = int(s["axis_state"])
        self.axis_state[i] = state
        if state == AxisState.FAULT and now > self.reset_grace_until:
            self._axis_fault(channel, now)  # one per channel; the axes are in cylinder_states

    def handle_feedback_run(self, run: list[tuple[int, int, bytes]], now: float) -> bool:
        """Apply a run of well-formed feedback frames (no cylinder twice) in one numpy pass;
        False (nothing applied) when a frame of the run fails its checksum."""
        channels = np.array([f[0] for f in run])
        index = np.array([f[1] for f in run]) - FEEDBACK_BASE_ID
        valid, s, counters = self.feedback_codec.decode(index, [f[2] for f in run])
        if not valid.all():
            return False
        k = len(self.layout.channels)
        for c, count in enumerate(np.bincount(channels, minlength=k).tolist()):
            if count:
                self.channel_stats[c]["rx"] += count
        own = self.cylinder_channel[index] == channels
        if not own.all():
            for c, count in enumerate(np.bincount(channels[~own], minlength=k).tolist()):
                if count:
                    self.channel_stats[c]["malformed"] += count  # feedback of a cylinder not on this channel
        last = self.feedback_counter[index]
        stale = own & (last == counters)
        fresh = own & ~stale
        faults: list[tuple[int, Callable[[], None]]] = []
        if stale.any():
            self.feedback_repeats[index[stale]] += 1
            for j in np.flatnonzero(stale & (self.feedback_repeats[index] >= self.config.stale_feedback_frames)):
                i, counter = int(index[j]), int(counters[j])
                faults.append((int(j), lambda i=i, counter=counter: self._stale_feedback(i, counter, now)))
        if fresh.any():
            counted = fresh & (last >= 0)
            if counted.any():
                lost = (counters[counted] - last[counted] - 1) % COUNTER_MODULO
                for c, count in enumerate(np.bincount(channels[counted], lost, minlength=k).tolist()):
                    self.channel_stats[c]["lost_frames"] += int(count)
            axes = index[fresh]
            self.feedback_counter[axes] = counters[fresh]
            self.feedback_repeats[axes] = 0
            self.feedback_time[axes] = now
            self.extension[axes] = s["position"][fresh]
            self.velocity[axes] = s["velocity"][fresh]
            self.pressure_a[axes] = s["pressure_a"][fresh]
            self.pressure_b[axes] = s["pressure_b"][fresh]
            states = s["axis_state"].astype(int)
            self.axis_state[axes] = states[fresh]
            self.version += 1
            if now > self.reset_grace_until:
                for j in np.flatnonzero(fresh & (states == _FAULT)):
                    c = int(channels[j])
                    faults.append((int(j), lambda c=c: self._axis_fault(c, now)))
        for _, raise_it in sorted(faults, key=lambda item: item[0]):
            raise_it()
        return True

    def handle_heartbeat(self, channel: int, s: dict[str, float], counter: int, now: float) -> None:
        name = self.layout.channels[channel].name
        if self.heartbeat_counter[channel] == counter:
            self.heartbeat_repeats[channel] += 1
            if self.heartbeat_repeats[channel] >= self.config.stale_feedback_frames:
                self.raise_fault(
                    FaultKind.HEARTBEAT_STALE,
                    name,
                    f"controller heartbeat counter stuck at {counter} for {self.heartbeat_repeats[channel]} frames",
                    now,
                )
            return
        self.heartbeat_counter[channel] = counter
        self.heartbeat_repeats[channel] = 0
        if self.first_heartbeat_time[channel] is None:
            self.first_heartbeat_time[channel] = now
            self.event(0, f"controller heartbeat on {name}")
        self.heartbeat_time[channel] = now
        self.controller_state[channel] = int(s["mc_state"])
        self.supply_pressure[channel] = s["supply_pressure"]

    def handle_emcy(self, channel: int, s: dict[str, float], now: float) -> None:
        axis, code = int(s["axis"]), int(s["fault_code"])
        if code == FaultCode.NONE:
            return
        on_axis = 0 <= axis < self.n_cylinders
        source = self.cylinder_names[axis] if on_axis else self.layout.channels[channel].name
        if on_axis:
            self.fault_code[axis] = code
        if now > self.reset_grace_until or code != FaultCode.ESTOP:
            where = source if on_axis else "controller"
            detail = f"EMCY from {where} on {self.layout.channels[channel].name}: {fault_name(code)}"
            self.raise_fault(FaultKind.EMCY, source, detail, now)

    def record_fault_code(self, s: dict[str, float]) -> None:
        axis = int(s["axis"])
        if 0 <= axis < self.n_cylinders:
            self.fault_code[axis] = int(s["fault_code"])

    def handle_diag(self, s: dict[str, float]) -> None:
        axis = int(s["axis"])
        if 0 <= axis < self.n_cylinders:
            self.valve_command[axis] = s["valve_command"]
            self.fault_code[axis] = int(s["fault_code"])

    # Supervision -------------------------------------------------------------------------
    def supervise(self, now: float, bus_down: list[str | None]) -> None:
        """Boot timeout, heartbeat loss and missing feedback (one fault per channel or cylinder)."""
        for k, channel in enumerate(self.layout.channels):
            if bus_down[k] is not None:
                continue
            last = self.heartbeat_time[k]
            if last is None:
                if now - self.started_at[k] > self.config.boot_timeout:
                    self.raise_fault(
                        FaultKind.BOOT_TIMEOUT,
                        channel.name,
                        f"no controller heartbeat on {channel.name} within boot_timeout {self.config.boot_timeout} s",
                        now,
                    )
                continue
            if now - last > self.config.heartbeat_timeout:
                self.raise_fault(
                    FaultKind.HEARTBEAT_LOST,
                    channel.name,
                    f"controller heartbeat lost on {channel.name} ({now - last:.3f} s, "
                    f"heartbeat_timeout {self.config.heartbeat_timeout} s)",
                    now,
                )
                continue
            first = self.first_heartbeat_time[k]
            if first is not None and now - first > self.config.feedback_timeout:
                on_channel = np.flatnonzero(self.cylinder_channel == k)
                for i in on_channel[now - self.feedback_time[on_channel] > self.config.feedback_timeout].tolist():
                    self.raise_fault(
                        FaultKind.FEEDBACK_MISSING,
                        self.cylinder_names[i],
                        f"feedback missing from {self.cylinder_names[i]} for more than feedback_timeout "
                        f"{self.config.feedback_timeout} s",
                        now,
                    )

    def alive_since(self, channel: int, now: float) -> float | None:
        """Time of the channel controller's first heartbeat while its heartbeat is alive, else None."""
        last = self.heartbeat_time[channel]
        if last is None or now - last > self.config.heartbeat_timeout:
            return None
        return self.first_heartbeat_time[channel]

    def axes_holding(self) -> bool:
        states = self.axis_state
        return bool(np.all((states == _HOLD) | (states == _ACTIVE)))

    def has_complete_feedback(self) -> bool:
        return not bool(np.any(np.isnan(self.extension)))

    # Resets ------------------------------------------------------------------------------
    def begin_reset(self, now: float, grace_until: float) -> None:
        """After a fault reset: frames still in flight from before must not re-latch the fault."""
        self.reset_grace_until = grace_until
        self.feedback_repeats[:] = 0
        self.heartbeat_repeats = [0] * len(self.layout.channels)
        for k in range(len(self.layout.channels)):
            if self.heartbeat_time[k] is None:
                self.started_at[k] = now  # a new boot timeout for a controller never heard

    def bus_reopened(self, channel: int, now: float) -> None:
        self.heartbeat_time[channel] = None
        self.first_heartbeat_time[channel] = None
        self.started_at[channel] = now

    def _stale_feedback(self, i: int, counter: int, now: float) -> None:
        self.raise_fault(
            FaultKind.FEEDBACK_STALE,
            self.cylinder_names[i],
            f"stale feedback from {self.cylinder_names[i]}: counter stuck at {counter} "
            f"for {self.feedback_repeats[i]} frames",
            now,
        )

    def _axis_fault(self, channel: int, now: float) -> None:
        name = self.layout.channels[channel].name
        self.raise_fault(FaultKind.AXIS_FAULT, name, f"axes in FAULT on {name}", now)
