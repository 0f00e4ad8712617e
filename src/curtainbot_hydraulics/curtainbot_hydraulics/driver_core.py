"""The driver's logic without ROS and without python-can: frames in, frames out.

`HydraulicsDriverCore` is fed received frames (`handle_frame`), joint commands
(`handle_command`), operator requests (`request_*`), bus errors (`report_bus_error`) and
a periodic `tick`; every call takes the steady-clock time [s] and returns the frames to
send. The node only converts messages and moves frames; every safety decision is here,
so it is tested without DDS and without a bus.
"""

from __future__ import annotations

import math
from collections import Counter, deque
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from curtainbot_hydraulics.bus_layout import BusLayout, build_layout
from curtainbot_hydraulics.bus_load import ChannelLoad, compute_bus_load
from curtainbot_hydraulics.codec import BatchCodec, Codec
from curtainbot_hydraulics.cylinder_mapping import CylinderMapping, CylinderSetpoints, JointFeedback
from curtainbot_hydraulics.driver_config import DriverConfig
from curtainbot_hydraulics.driver_state_machine import DriverState, DriverStateMachine, Transition
from curtainbot_hydraulics.exceptions import (
    ChecksumError,
    CodecError,
    CommandRejectedError,
    HydraulicsConfigError,
    HydraulicsError,
    UnknownFrameError,
)
from curtainbot_hydraulics.protocol import (
    COUNTER_MODULO,
    FEEDBACK_BASE_ID,
    AxisState,
    FaultCode,
    SetpointMode,
)
from curtainbot_model.config import RobotConfig
from curtainbot_model.exceptions import ModelError

OK, WARN, ERROR = 0, 1, 2  # diagnostic_msgs/DiagnosticStatus levels
TOKEN_BURST = 2.0  # set-point frames per cylinder that may go out back to back
_HOLD, _ACTIVE, _FAULT = int(AxisState.HOLD), int(AxisState.ACTIVE), int(AxisState.FAULT)  # for numpy comparisons


@dataclass(frozen=True)
class OutFrame:
    channel: int  # index into the layout's channels
    frame_id: int
    data: bytes
    name: str


@dataclass(frozen=True)
class DiagnosticEntry:
    name: str
    level: int
    message: str
    values: dict[str, str]


def fault_name(code: int) -> str:
    try:
        return FaultCode(code).name
    except ValueError:
        return f"0x{code:04x}"


class HydraulicsDriverCore:
    """Protocol engine and safety logic of the hydraulics driver."""

    def __init__(self, config: DriverConfig, robot: RobotConfig, codec: Codec, now: float) -> None:
        self.config = config.validate()
        self.robot = robot
        self.codec = codec
        self.mapping = CylinderMapping(robot)
        self.layout: BusLayout = build_layout(
            config.layout, robot.cylinder_names, config.bitrate, config.fd, config.data_bitrate
        )
        if len(config.channels) != len(self.layout.channels):
            raise HydraulicsConfigError(
                f"layout {config.layout} has {len(self.layout.channels)} channels "
                f"({', '.join(c.name for c in self.layout.channels)}), but channels lists {len(config.channels)}"
            )
        self.bus_loads: list[ChannelLoad] = compute_bus_load(
            codec.database, self.layout, config.setpoint_rate, config.feedback_rate
        )
        self.machine = DriverStateMachine(config.enable_timeout, config.stopping_time)
        n = len(robot.cylinder_names)
        self.n_cylinders = n
        self.cylinder_channel = np.array([self.layout.channel_of(i) for i in range(n)])
        self.setpoint_names = [f"PC_Setpoint_{name}" for name in robot.cylinder_names]
        # The 30 set-point frames are encoded, and the 30 feedback frames decoded, in one numpy pass each.
        self.setpoint_codec = BatchCodec(codec, self.setpoint_names)
        self.feedback_codec = BatchCodec(codec, [f"MC_Feedback_{name}" for name in robot.cylinder_names])
        self.setpoint_counter = np.full(n, -1, dtype=np.int64)  # last counter sent, per cylinder
        self._setpoint_channels = self.cylinder_channel.tolist()
        self._setpoint_ids = self.setpoint_codec.frame_ids.tolist()
        self.feedback_version = 0  # counts feedback updates (joint_feedback is cached on it)
        self._joint_feedback_cache: tuple[int, JointFeedback | None] | None = None
        self.joint_index = {name: j for j, name in enumerate(robot.joint_names)}
        self.mode = SetpointMode[config.force_mode]
        # Feedback, per cylinder.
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
        self.setpoint_extension = np.full(n, np.nan)  # last sent [m]
        # Controller heartbeat, per channel.
        k = len(self.layout.channels)
        self.started_at = np.full(k, now)  # bus (re)opened
        self.heartbeat_time: list[float | None] = [None] * k
        self.first_heartbeat_time: list[float | None] = [None] * k
        self.heartbeat_counter = [-1] * k
        self.heartbeat_repeats = [0] * k
        self.controller_state = [int(AxisState.INIT)] * k
        self.supply_pressure = [math.nan] * k
        self.bus_down: list[str | None] = [None] * k
        # Commands.
        self.latest: CylinderSetpoints | None = None
        self.pending = False
        self.last_command_time = -math.inf
        self.watchdog_tripped_at = -math.inf
        self.tokens = TOKEN_BURST
        self.token_time = now
        # Cyclic output.
        self.tx_counter: dict[tuple[int, int], int] = {}
        self.next_heartbeat = now
        self.next_estop = now
        self.last_device_command: int | None = None
        self.reset_pulse_until = -math.inf
        self.reset_grace_until = -math.inf
        # Reporting.
        self.stats: Counter[str] = Counter()
        self.channel_stats: list[Counter[str]] = [Counter() for _ in range(k)]
        self.last_clamps: tuple[str, ...] = ()
        self.last_saturated: tuple[str, ...] = ()
        self.last_rejection = ""
        self.events: deque[tuple[int, str]] = deque(maxlen=100)
        for load in self.bus_loads:
            if load.worst_case_load > config.max_bus_load:
                self._event(
                    WARN,
                    f"channel {load.channel}: worst-case bus load {100 * load.worst_case_load:.1f} % exceeds "
                    f"{100 * config.max_bus_load:.0f} %",
                )

    # Inputs ------------------------------------------------------------------------------
    def handle_frame(self, channel: int, frame_id: int, data: bytes, now: float) -> None:
        """Decode one received frame; nothing raises (bad frames are counted and ignored)."""
        stats = self.channel_stats[channel]
        stats["rx"] += 1
        try:
            frame = self.codec.decode(frame_id, data)
        except UnknownFrameError:
            stats["unknown_ids"] += 1
            return
        except ChecksumError as error:
            stats["checksum_errors"] += 1
            total = sum(s["checksum_errors"] for s in self.channel_stats)
            if total > self.config.max_checksum_errors:
                self._fault(f"checksum error on {self.layout.channels[channel].name}: {error}", now)
            return
        except CodecError:
            stats["malformed"] += 1
            return
        name = frame.name
        if name.startswith("MC_Feedback_"):
            self._handle_feedback(channel, frame.frame_id - FEEDBACK_BASE_ID, frame.signals, frame.counter, now)
        elif name == "MC_Heartbeat":
            self._handle_heartbeat(channel, frame.signals, frame.counter, now)
        elif name == "MC_Emcy":
            self._handle_emcy(channel, frame.signals, now)
        elif name == "MC_Diag":
            axis = int(frame.signals["axis"])
            if 0 <= axis < self.n_cylinders:
                self.valve_command[axis] = frame.signals["valve_command"]
                self.fault_code[axis] = int(frame.signals["fault_code"])
        else:
            stats["unexpected"] += 1  # a PC frame from another sender

    def handle_frames(self, frames: Sequence[tuple[int, int, bytes]], now: float) -> None:
        """`handle_frame` for each (channel, frame ID, data) in order, with the feedback frames batched.

        A run of consecutive well-formed feedback frames with no cylinder twice is decoded and
        applied in one numpy pass, with faults raised in frame order: the same result as
        handling the frames one by one. A run with a checksum error goes frame by frame.
        """
        run: list[tuple[int, int, bytes]] = []
        seen: set[int] = set()
        low, high, size = FEEDBACK_BASE_ID, FEEDBACK_BASE_ID + self.n_cylinders, self.feedback_codec.length
        for frame in frames:
            frame_id = frame[1]
            if low <= frame_id < high and len(frame[2]) == size:
                if frame_id in seen:
                    self._handle_feedback_run(run, now)
                    run, seen = [], set()
                run.append(frame)
                seen.add(frame_id)
                continue
            if run:
                self._handle_feedback_run(run, now)
                run, seen = [], set()
            self.handle_frame(frame[0], frame_id, frame[2], now)
        if run:
            self._handle_feedback_run(run, now)

    def _handle_feedback_run(self, run: list[tuple[int, int, bytes]], now: float) -> None:
        if len(run) == 1:
            self.handle_frame(run[0][0], run[0][1], run[0][2], now)
            return
        channels = np.array([f[0] for f in run])
        index = np.array([f[1] for f in run]) - FEEDBACK_BASE_ID
        valid, s, counters = self.feedback_codec.decode(index, [f[2] for f in run])
        if not valid.all():
            for channel, frame_id, data in run:
                self.handle_frame(channel, frame_id, data, now)
            return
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
        faults: list[tuple[int, str]] = []
        if stale.any():
            stale_axes = index[stale]
            self.feedback_repeats[stale_axes] += 1
            for j in np.flatnonzero(stale & (self.feedback_repeats[index] >= self.config.stale_feedback_frames)):
                i = int(index[j])
                faults.append(
                    (
                        int(j),
                        f"stale feedback from {self.robot.cylinder_names[i]}: counter stuck at {int(counters[j])} "
                        f"for {self.feedback_repeats[i]} frames",
                    )
                )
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
            self.feedback_version += 1
            if now > self.reset_grace_until:
                for j in np.flatnonzero(fresh & (states == _FAULT)):
                    faults.append((int(j), f"axes in FAULT on {self.layout.channels[int(channels[j])].name}"))
        for _, reason in sorted(faults, key=lambda item: item[0]):
            self._fault(reason, now)

    def _handle_feedback(self, channel: int, i: int, s: dict[str, float], counter: int, now: float) -> None:
        if self.cylinder_channel[i] != channel:
            self.channel_stats[channel]["malformed"] += 1  # feedback of a cylinder that is not on this channel
            return
        last = int(self.feedback_counter[i])
        if last == counter:
            self.feedback_repeats[i] += 1
            if self.feedback_repeats[i] >= self.config.stale_feedback_frames:
                self._fault(
                    f"stale feedback from {self.robot.cylinder_names[i]}: counter stuck at {counter} "
                    f"for {self.feedback_repeats[i]} frames",
                    now,
                )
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
        self.feedback_version += 1
        state = int(s["axis_state"])
        self.axis_state[i] = state
        if state == AxisState.FAULT and now > self.reset_grace_until:
            # One latched reason per channel (not one per axis); the axes are in cylinder_states.
            self._fault(f"axes in FAULT on {self.layout.channels[channel].name}", now)

    def _handle_heartbeat(self, channel: int, s: dict[str, float], counter: int, now: float) -> None:
        if self.heartbeat_counter[channel] == counter:
            self.heartbeat_repeats[channel] += 1
            if self.heartbeat_repeats[channel] >= self.config.stale_feedback_frames:
                self._fault(f"stale controller heartbeat on {self.layout.channels[channel].name}", now)
            return
        self.heartbeat_counter[channel] = counter
        self.heartbeat_repeats[channel] = 0
        if self.first_heartbeat_time[channel] is None:
            self.first_heartbeat_time[channel] = now
            self._event(OK, f"controller heartbeat on {self.layout.channels[channel].name}")
        self.heartbeat_time[channel] = now
        self.controller_state[channel] = int(s["mc_state"])
        self.supply_pressure[channel] = s["supply_pressure"]

    def _handle_emcy(self, channel: int, s: dict[str, float], now: float) -> None:
        axis, code = int(s["axis"]), int(s["fault_code"])
        if code == FaultCode.NONE:
            return
        where = self.robot.cylinder_names[axis] if 0 <= axis < self.n_cylinders else "controller"
        if 0 <= axis < self.n_cylinders:
            self.fault_code[axis] = code
        if now > self.reset_grace_until or code != FaultCode.ESTOP:
            self._fault(f"EMCY from {where} on {self.layout.channels[channel].name}: {fault_name(code)}", now)

    def handle_command(
        self,
        names: Sequence[str],
        position: Sequence[float],
        velocity: Sequence[float],
        effort: Sequence[float],
        now: float,
    ) -> list[OutFrame]:
        """Validate and map a joint command; return the set-point frames it releases now.

        Raises CommandRejectedError (wrong size, unknown or duplicate names, non-finite values).
        """
        try:
            q, qd, tau = self._checked_command(names, position, velocity, effort)
        except CommandRejectedError as error:
            self.stats["rejected_commands"] += 1
            self.last_rejection = str(error)
            raise
        try:
            setpoints = self.mapping.compute_setpoints(q, qd, tau)
        except (ModelError, HydraulicsError, FloatingPointError) as error:
            self.stats["rejected_commands"] += 1
            self.last_rejection = f"mapping failed: {error}"
            raise CommandRejectedError(self.last_rejection) from error
        self.latest = setpoints
        self.pending = True
        self.last_command_time = now
        self.last_clamps = tuple(c.describe() for c in setpoints.clamps)
        self.last_saturated = setpoints.saturated_joints
        if setpoints.clamps:
            self.stats["clamped_commands"] += 1
        return self._release_setpoints(now)

    def _checked_command(
        self, names: Sequence[str], position: Sequence[float], velocity: Sequence[float], effort: Sequence[float]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        n = len(self.joint_index)
        if len(names) != n or len(set(names)) != n:
            raise CommandRejectedError(
                f"joint_commands names {len(names)} joints ({len(set(names))} distinct), expected {n}"
            )
        unknown = [name for name in names if name not in self.joint_index]
        if unknown:
            raise CommandRejectedError(f"unknown joints {unknown[:5]}; expected {', '.join(self.joint_index)}")
        order = np.array([self.joint_index[name] for name in names])
        arrays = []
        for label, values, required in (
            ("position", position, True),
            ("velocity", velocity, False),
            ("effort", effort, False),
        ):
            if len(values) == 0 and not required:
                arrays.append(np.zeros(n))
                continue
            if len(values) != n:
                raise CommandRejectedError(f"joint_commands {label} has {len(values)} values, expected {n}")
            array = np.asarray(values, dtype=float)
            bad = np.flatnonzero(~np.isfinite(array))
            if bad.size:
                raise CommandRejectedError(f"joint_commands {label} is not finite for {[names[b] for b in bad[:5]]}")
            canonical = np.empty(n)
            canonical[order] = array
            arrays.append(canonical)
        return arrays[0], arrays[1], arrays[2]

    # Requests ----------------------------------------------------------------------------
    def request_enable(self, now: float) -> tuple[Transition, list[OutFrame]]:
        result = self.machine.request_enable(now)
        self._event(OK if result.ok else WARN, f"enable: {result.message}")
        return result, self._control_frames_if_changed(now)

    def request_disable(self, now: float) -> tuple[Transition, list[OutFrame]]:
        result = self.machine.request_disable(now)
        self._event(OK, f"disable: {result.message}")
        return result, self._control_frames_if_changed(now)

    def request_estop(self, now: float, reason: str = "e-stop requested") -> tuple[Transition, list[OutFrame]]:
        """Latch the e-stop; the e-stop frames go out at once, on every channel."""
        result = self.machine.request_estop(now, reason)
        self._event(ERROR, f"E-STOP: {reason}")
        self.next_estop = now + self.config.heartbeat_period
        frames = [self._encode(k, "PC_EStop", {"estop": 1}) for k in range(len(self.layout.channels))]
        return result, frames + self._control_frames_if_changed(now)

    def request_reset(self, now: float) -> tuple[Transition, list[OutFrame]]:
        result = self.machine.request_reset(now)
        self._event(OK, f"reset faults: {result.message}")
        if self.machine.state == DriverState.DISABLED and "reset (" in result.message:
            # Fault reset pulse (rising edge on PC_Control.fault_reset) for three heartbeats;
            # feedback still in flight from before the reset must not re-latch the fault.
            self.reset_pulse_until = now + 3 * self.config.heartbeat_period
            self.reset_grace_until = self.reset_pulse_until + self.config.feedback_timeout
            for stats in self.channel_stats:
                stats["checksum_errors"] = 0
            self.feedback_repeats[:] = 0
            self.heartbeat_repeats = [0] * len(self.layout.channels)
            for k in range(len(self.layout.channels)):
                if self.heartbeat_time[k] is None:
                    self.started_at[k] = now  # a new boot timeout for a controller never heard
            self.last_device_command = None
        return result, self._control_frames_if_changed(now)

    def report_bus_error(self, channel: int, message: str, now: float) -> None:
        self.channel_stats[channel]["bus_errors"] += 1
        self.bus_down[channel] = message
        self._fault(f"bus error on {self.layout.channels[channel].name}: {message}", now)

    def report_bus_reopened(self, channel: int, now: float) -> None:
        self.channel_stats[channel]["reopens"] += 1
        self.bus_down[channel] = None
        self.heartbeat_time[channel] = None
        self.first_heartbeat_time[channel] = None
        self.started_at[channel] = now
        self._event(OK, f"bus {self.layout.channels[channel].name} reopened")

    # Periodic ----------------------------------------------------------------------------
    def tick(self, now: float) -> list[OutFrame]:
        """Supervise (boot, heartbeat, feedback timeouts, watchdog), advance the state machine,
        and return the due frames (control/heartbeat, e-stop repeats, pending set-points)."""
        self._supervise(now)
        fresh = now - self.last_command_time <= self.config.effective_command_timeout
        was_active = self.machine.sends_setpoints
        message = self.machine.update(now, self._axes_holding(), fresh, self._activation_ok())
        if message:
            self._event(WARN if message.startswith("watchdog") else OK, message)
            if was_active and message.startswith("watchdog"):
                self.stats["watchdog_trips"] += 1
                self.watchdog_tripped_at = now
        frames = self._control_frames_if_changed(now)
        if now >= self.next_heartbeat:
            frames += self._control_frames(now)
        if self.machine.state == DriverState.ESTOP and now >= self.next_estop:
            self.next_estop = max(self.next_estop + self.config.heartbeat_period, now)
            frames += [self._encode(k, "PC_EStop", {"estop": 1}) for k in range(len(self.layout.channels))]
        if self.pending:
            frames += self._release_setpoints(now)
        return frames

    def _supervise(self, now: float) -> None:
        for k, channel in enumerate(self.layout.channels):
            if self.bus_down[k] is not None:
                continue
            last = self.heartbeat_time[k]
            if last is None:
                if now - self.started_at[k] > self.config.boot_timeout:
                    self._fault(
                        f"no controller heartbeat on {channel.name} within boot_timeout {self.config.boot_timeout} s",
                        now,
                    )
                continue
            if now - last > self.config.heartbeat_timeout:
                self._fault(f"controller heartbeat lost on {channel.name} ({now - last:.3f} s)", now)
                continue
            first = self.first_heartbeat_time[k]
            if first is not None and now - first > self.config.feedback_timeout:
                on_channel = np.flatnonzero(self.cylinder_channel == k)
                late = on_channel[now - self.feedback_time[on_channel] > self.config.feedback_timeout]
                if late.size:
                    names = [self.robot.cylinder_names[i] for i in late[:4]]
                    self._fault(f"feedback missing from {', '.join(names)}{' ...' if late.size > 4 else ''}", now)

    def _axes_holding(self) -> bool:
        states = self.axis_state
        return bool(np.all((states == _HOLD) | (states == _ACTIVE)))

    def _activation_ok(self) -> bool:
        """HOLD -> ACTIVE only when the latest set-points are near the measured extensions."""
        if self.latest is None or np.any(np.isnan(self.extension)):
            return False
        error = np.abs(self.latest.extension - self.extension)
        worst = int(np.argmax(error))
        if error[worst] > self.config.max_activation_error:
            self.stats["activation_refused"] += 1
            if self.stats["activation_refused"] % 50 == 1:
                self._event(
                    WARN,
                    f"activation refused: {self.robot.cylinder_names[worst]} set-point is {error[worst]:.4f} m from "
                    f"its measured extension (max_activation_error {self.config.max_activation_error} m)",
                )
            return False
        return True

    def _release_setpoints(self, now: float) -> list[OutFrame]:
        if not self.machine.sends_setpoints or self.latest is None:
            return []
        self.tokens = min(TOKEN_BURST, self.tokens + (now - self.token_time) * self.config.setpoint_rate)
        self.token_time = now
        if self.tokens < 1.0:
            return []
        self.tokens -= 1.0
        self.pending = False
        sp = self.latest
        counters = (self.setpoint_counter + 1) % COUNTER_MODULO
        payloads = self.setpoint_codec.encode(
            {"position": sp.extension, "velocity": sp.velocity, "force": sp.force, "mode": float(self.mode)}, counters
        )
        self.setpoint_counter = counters
        frames = [
            OutFrame(channel, frame_id, data, name)
            for channel, frame_id, data, name in zip(
                self._setpoint_channels, self._setpoint_ids, payloads, self.setpoint_names
            )
        ]
        self.setpoint_extension[:] = sp.extension
        self.stats["setpoint_cycles"] += 1
        return frames

    def _control_frames_if_changed(self, now: float) -> list[OutFrame]:
        if int(self.machine.device_command) != self.last_device_command:
            return self._control_frames(now)
        return []

    def _control_frames(self, now: float) -> list[OutFrame]:
        self.next_heartbeat = max(self.next_heartbeat + self.config.heartbeat_period, now)
        command = int(self.machine.device_command)
        self.last_device_command = command
        values = {
            "command": float(command),
            "fault_reset": 1.0 if now < self.reset_pulse_until else 0.0,
            "pc_state": float(self.machine.state),
        }
        return [self._encode(k, "PC_Control", values) for k in range(len(self.layout.channels))]

    def _encode(self, channel: int, name: str, values: dict[str, float]) -> OutFrame:
        frame_id = self.codec.frame_id(name)
        key = (channel, frame_id)
        counter = self.tx_counter.get(key, -1) + 1
        self.tx_counter[key] = counter % COUNTER_MODULO
        return OutFrame(channel, frame_id, self.codec.encode(name, values, counter), name)

    # Outputs -----------------------------------------------------------------------------
    def has_complete_feedback(self) -> bool:
        return not bool(np.any(np.isnan(self.extension)))

    def joint_feedback(self) -> JointFeedback | None:
        """Joint state from the latest feedback, or None until every cylinder has reported."""
        cache = self._joint_feedback_cache
        if cache is not None and cache[0] == self.feedback_version:
            return cache[1]
        result = None
        if self.has_complete_feedback():
            try:
                result = self.mapping.compute_joint_feedback(
                    self.extension, self.velocity, self.pressure_a, self.pressure_b
                )
            except ModelError as error:
                self.stats["feedback_mapping_errors"] += 1
                self.last_rejection = f"feedback mapping failed: {error}"
                return None  # not cached: counted once per call, as before
        self._joint_feedback_cache = (self.feedback_version, result)
        return result

    def diagnostics(self, now: float) -> list[DiagnosticEntry]:
        m = self.machine
        level = ERROR if m.state in (DriverState.FAULT, DriverState.ESTOP) else OK
        command_age = now - self.last_command_time
        if m.state == DriverState.ENABLED and m.holding and self.stats["watchdog_trips"]:
            level = max(level, WARN)
        state_message = m.label + (f": {'; '.join(m.faults)}" if m.faults else "")
        entries = [
            DiagnosticEntry(
                "hydraulics_driver: state",
                level,
                state_message,
                {
                    "state": m.label,
                    "device_command": m.device_command.name,
                    "faults": "; ".join(m.faults),
                    "command_age_s": f"{command_age:.4f}" if math.isfinite(command_age) else "never",
                    "command_timeout_s": f"{self.config.effective_command_timeout:.4f}",
                    "watchdog_trips": str(self.stats["watchdog_trips"]),
                    "rejected_commands": str(self.stats["rejected_commands"]),
                    "last_rejection": self.last_rejection,
                    "setpoint_cycles": str(self.stats["setpoint_cycles"]),
                },
            )
        ]
        clamp_text = "; ".join(self.last_clamps[:6]) + (" ..." if len(self.last_clamps) > 6 else "")
        saturated = ", ".join(self.last_saturated)
        entries.append(
            DiagnosticEntry(
                "hydraulics_driver: limits",
                WARN if (self.last_clamps or self.last_saturated) else OK,
                (f"clamped: {clamp_text}" if clamp_text else "no clamp")
                + (f"; torque saturated: {saturated}" if saturated else ""),
                {
                    "clamps": str(len(self.last_clamps)),
                    "clamped": clamp_text,
                    "saturated_modules": saturated,
                    "clamped_commands": str(self.stats["clamped_commands"]),
                },
            )
        )
        for k, channel in enumerate(self.layout.channels):
            s = self.channel_stats[k]
            load = self.bus_loads[k]
            last = self.heartbeat_time[k]
            down = self.bus_down[k]
            channel_level = ERROR if down else (WARN if load.worst_case_load > self.config.max_bus_load else OK)
            entries.append(
                DiagnosticEntry(
                    f"hydraulics_driver: can {channel.name}",
                    channel_level,
                    f"bus down: {down}" if down else "ok",
                    {
                        "channel": self.config.channels[k],
                        "bitrate": str(channel.bitrate),
                        "fd": str(channel.fd),
                        "worst_case_load": f"{load.worst_case_load:.3f}",
                        "heartbeat_age_s": f"{now - last:.4f}" if last is not None else "never",
                        "controller_state": AxisState(self.controller_state[k]).name
                        if self.controller_state[k] in AxisState._value2member_map_
                        else str(self.controller_state[k]),
                        "supply_pressure_pa": f"{self.supply_pressure[k]:.0f}",
                        **{
                            key: str(s[key])
                            for key in (
                                "rx",
                                "tx",
                                "unknown_ids",
                                "malformed",
                                "checksum_errors",
                                "lost_frames",
                                "unexpected",
                                "bus_errors",
                                "send_errors",
                                "reopens",
                            )
                        },
                    },
                )
            )
        return entries

    def count_sent(self, channel: int, frames: int = 1) -> None:
        self.channel_stats[channel]["tx"] += frames

    def _fault(self, reason: str, now: float) -> None:
        if self.machine.raise_fault(reason, now):
            self._event(ERROR, f"FAULT: {reason}")

    def _event(self, level: int, text: str) -> None:
        self.events.append((level, text))
