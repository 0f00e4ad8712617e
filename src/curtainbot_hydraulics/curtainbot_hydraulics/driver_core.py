"""The driver's logic without ROS and without python-can: frames in, frames out.

`HydraulicsDriverCore` is fed received frames (`handle_frame(s)`), joint commands
(`handle_command`), operator requests (`request_*`), bus errors (`report_bus_error`) and
a periodic `tick`; every call takes the steady-clock time [s] and returns the frames to
send. It composes single-purpose parts: the state machine (driver_state_machine), the
feedback and heartbeat supervision (feedback_monitor), the set-point scheduling
(setpoint_scheduler), the vacuum gripper (gripper) and the diagnostics
(driver_diagnostics). The node only converts messages and moves frames; every safety
decision is here, so it is tested without DDS and without a bus.
"""

from __future__ import annotations

import math
from collections import Counter, deque
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from curtainbot_hydraulics.bus_layout import BusLayout, build_layout, gripper_channel
from curtainbot_hydraulics.bus_load import ChannelLoad, compute_bus_load
from curtainbot_hydraulics.codec import BatchCodec, Codec
from curtainbot_hydraulics.cylinder_mapping import CylinderMapping, CylinderSetpoints, JointFeedback
from curtainbot_hydraulics.driver_config import DriverConfig
from curtainbot_hydraulics.driver_diagnostics import DiagnosticEntry, build_diagnostics
from curtainbot_hydraulics.driver_state_machine import Cause, DriverState, DriverStateMachine, Transition
from curtainbot_hydraulics.episodes import ERROR, OK, WARN, Episodes
from curtainbot_hydraulics.exceptions import (
    ChecksumError,
    CodecError,
    CommandRejectedError,
    HydraulicsConfigError,
    HydraulicsError,
    StaleCommandError,
    UnknownFrameError,
)
from curtainbot_hydraulics.faults import GRIPPER_SOURCE, Fault, FaultKind
from curtainbot_hydraulics.feedback_monitor import FeedbackMonitor
from curtainbot_hydraulics.gripper import GripperDriver, GripperStatus, SuctionResult
from curtainbot_hydraulics.protocol import COUNTER_MODULO, FEEDBACK_BASE_ID, AxisState, FaultCode, SetpointMode
from curtainbot_hydraulics.setpoint_scheduler import OutFrame, SetpointScheduler
from curtainbot_model.config import RobotConfig
from curtainbot_model.exceptions import ModelError

__all__ = ["ERROR", "OK", "WARN", "DiagnosticEntry", "HydraulicsDriverCore", "OutFrame", "StatusSnapshot"]

# Episodes (one WARN when they start, one INFO when they end).
STALE_COMMANDS = "stale_commands"
LARGE_CLAMP = "large_clamp"
ACTIVATION_REFUSED = "activation_refused"


@dataclass(frozen=True)
class StatusSnapshot:
    """The driver's safety state as plain data (ros_conversions turns it into DriverStatus)."""

    state: DriverState
    active: bool
    enable_required: bool
    faults: tuple[Fault, ...]
    channels: tuple[str, ...]
    controller_states: tuple[int, ...]
    gripper: GripperStatus | None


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
        n, k = len(robot.cylinder_names), len(self.layout.channels)
        self.n_cylinders = n
        self.joint_index = {name: j for j, name in enumerate(robot.joint_names)}
        self.stats: Counter[str] = Counter()
        self.channel_stats: list[Counter[str]] = [Counter() for _ in range(k)]
        self.events: deque[tuple[int, str]] = deque(maxlen=100)
        self.episodes = Episodes(self._event)
        self.monitor = FeedbackMonitor(
            config,
            robot.cylinder_names,
            self.layout,
            BatchCodec(codec, [f"MC_Feedback_{name}" for name in robot.cylinder_names]),
            self.channel_stats,
            self._fault,
            self._event,
            now,
        )
        setpoint_names = [f"PC_Setpoint_{name}" for name in robot.cylinder_names]
        self.scheduler = SetpointScheduler(
            BatchCodec(codec, setpoint_names),
            setpoint_names,
            self.monitor.cylinder_channel.tolist(),
            config.setpoint_rate,
            SetpointMode[config.force_mode],
            now,
        )
        channel = gripper_channel(self.layout, robot.cylinder_names)
        self.gripper = GripperDriver(channel, config, self._encode, self._fault, now) if channel is not None else None
        self._joint_feedback_cache: tuple[int, JointFeedback | None] | None = None
        self.last_command_time = -math.inf
        self.watchdog_tripped_at = -math.inf
        self.bus_down: list[str | None] = [None] * k
        # Cyclic output.
        self.tx_counter: dict[tuple[int, int], int] = {}
        self.next_heartbeat = now
        self.next_estop = now
        self.last_device_command: int | None = None
        self.reset_pulse_until = -math.inf
        # Reporting.
        self.last_clamps: tuple[str, ...] = ()
        self.last_saturated: tuple[str, ...] = ()
        self.last_rejection = ""
        self.largest_clamp = 0.0  # [m] of extension, latest command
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
                name = self.layout.channels[channel].name
                self._fault(FaultKind.CHECKSUM, name, f"checksum error on {name}: {error}", now)
            return
        except CodecError:
            stats["malformed"] += 1
            return
        name = frame.name
        if name.startswith("MC_Feedback_"):
            self.monitor.handle_feedback(channel, frame.frame_id - FEEDBACK_BASE_ID, frame.signals, frame.counter, now)
        elif name == "MC_Heartbeat":
            self.monitor.handle_heartbeat(channel, frame.signals, frame.counter, now)
        elif name == "MC_Emcy":
            code = int(frame.signals["fault_code"])
            if code == FaultCode.VACUUM_LOW:
                self._fault(FaultKind.VACUUM_LOST, GRIPPER_SOURCE, "EMCY VACUUM_LOW from the controller", now)
            elif code == FaultCode.ESTOP and self.machine.state == DriverState.ESTOP:
                self.monitor.record_fault_code(frame.signals)  # the controller acknowledges our e-stop
            else:
                self.monitor.handle_emcy(channel, frame.signals, now)
        elif name == "MC_Diag":
            self.monitor.handle_diag(frame.signals)
        elif name == "MC_Gripper":
            if self.gripper is not None and channel == self.gripper.channel:
                self.gripper.handle_feedback(frame.signals, frame.counter, now)
            else:
                stats["malformed"] += 1  # gripper feedback on a channel without the gripper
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
        low, high, size = FEEDBACK_BASE_ID, FEEDBACK_BASE_ID + self.n_cylinders, self.monitor.feedback_codec.length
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
        if len(run) == 1 or not self.monitor.handle_feedback_run(run, now):
            for channel, frame_id, data in run:
                self.handle_frame(channel, frame_id, data, now)

    def handle_command(
        self,
        names: Sequence[str],
        position: Sequence[float],
        velocity: Sequence[float],
        effort: Sequence[float],
        now: float,
        age: float | None = None,
    ) -> list[OutFrame]:
        """Validate and map a joint command; return the set-point frames it releases now.

        `age`: now minus the command's stamp on the driver's clock [s] (None: not checked).
        Raises CommandRejectedError (stale or future stamp, wrong size, unknown or duplicate
        names, non-finite values); a rejected command changes nothing.
        """
        try:
            if age is not None:
                self._check_age(age)
            q, qd, tau = self._checked_command(names, position, velocity, effort)
        except CommandRejectedError as error:
            self._reject(str(error))
            raise
        try:
            setpoints = self.mapping.compute_setpoints(q, qd, tau)
        except (ModelError, HydraulicsError, FloatingPointError) as error:
            self._reject(f"mapping failed: {error}")
            raise CommandRejectedError(self.last_rejection) from error
        if self.episodes.is_active(STALE_COMMANDS):
            self.episodes.end(
                STALE_COMMANDS, f"joint_commands accepted again ({self.stats['stale_commands']} rejected by stamp)"
            )
        self.scheduler.submit(setpoints)
        self.last_command_time = now
        self._report_clamps(setpoints)
        return self._release_setpoints(now)

    def _check_age(self, age: float) -> None:
        if not math.isfinite(age) or age > self.config.max_command_age or age < -self.config.max_command_future:
            self.stats["stale_commands"] += 1
            text = (
                f"joint_commands stamped {age:.4f} s ago (max_command_age {self.config.max_command_age} s, "
                f"max_command_future {self.config.max_command_future} s)"
            )
            self.episodes.begin(STALE_COMMANDS, f"{text}: rejecting stale or future commands")
            raise StaleCommandError(text)

    def _reject(self, reason: str) -> None:
        self.stats["rejected_commands"] += 1
        self.last_rejection = reason

    def _report_clamps(self, setpoints: CylinderSetpoints) -> None:
        self.last_clamps = tuple(c.describe() for c in setpoints.clamps)
        self.last_saturated = setpoints.saturated_joints
        if setpoints.clamps:
            self.stats["clamped_commands"] += 1
        excess = [abs(c.requested - c.clamped) for c in setpoints.clamps if c.quantity == "extension"]
        self.largest_clamp = max(excess, default=0.0)
        if self.largest_clamp > self.config.clamp_warning_margin:
            self.stats["large_clamps"] += 1
            worst = max(
                (c for c in setpoints.clamps if c.quantity == "extension"), key=lambda c: abs(c.requested - c.clamped)
            )
            self.episodes.begin(
                LARGE_CLAMP,
                f"joint_commands clamped by {self.largest_clamp:.4f} m (clamp_warning_margin "
                f"{self.config.clamp_warning_margin} m): {worst.describe()}",
            )
        else:
            self.episodes.end(LARGE_CLAMP, "joint_commands within the stroke again")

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
        self._event(OK if result.ok else WARN, f"enable: {result.reason}")
        return result, self._control_frames_if_changed(now)

    def request_disable(self, now: float) -> tuple[Transition, list[OutFrame]]:
        result = self.machine.request_disable(now)
        self._event(OK, f"disable: {result.reason}")
        return result, self._control_frames_if_changed(now)

    def request_hold(self, now: float) -> tuple[Transition, list[OutFrame]]:
        result = self.machine.request_hold(now)
        self._event(OK, f"hold: {result.reason}")
        return result, self._control_frames_if_changed(now)

    def request_estop(self, now: float, source: str = "service") -> tuple[Transition, list[OutFrame]]:
        """Latch the e-stop (a fault ESTOP from `source`); the e-stop frames go out at once, on every channel."""
        result = self.machine.request_estop(Fault(FaultKind.ESTOP, source, f"e-stop requested by {source}", now), now)
        self._event(ERROR, f"E-STOP from {source}")
        self.next_estop = now + self.config.heartbeat_period
        frames = [self._encode(k, "PC_EStop", {"estop": 1}) for k in range(len(self.layout.channels))]
        return result, frames + self._control_frames_if_changed(now)

    def request_reset(self, now: float) -> tuple[Transition, list[OutFrame]]:
        result = self.machine.request_reset(now)
        self._event(OK, f"reset faults: {result.reason}")
        if result.cause == Cause.RESET:
            # Fault reset pulse (rising edge on PC_Control.fault_reset) for three heartbeats;
            # feedback still in flight from before the reset must not re-latch the fault.
            self.reset_pulse_until = now + 3 * self.config.heartbeat_period
            self.monitor.begin_reset(now, self.reset_pulse_until + self.config.feedback_timeout)
            if self.gripper is not None:
                self.gripper.repeats = 0
            for stats in self.channel_stats:
                stats["checksum_errors"] = 0
            self.last_device_command = None
        return result, self._control_frames_if_changed(now)

    def request_suction(self, on: bool, now: float) -> tuple[SuctionResult, list[OutFrame]]:
        """Suction on (granted unless DISABLED or without gripper feedback) or off (a release: only in
        ENABLED/ACTIVE with the gripper channel's axes reporting ACTIVE, the only state in which the
        controller vents); the PC_Gripper frame goes out at once when the command changes."""
        if self.gripper is None:
            return SuctionResult(False, "refused: this layout has no gripper channel"), []
        channel_axes = self.monitor.cylinder_channel == self.gripper.channel
        axes_active = bool(np.all(self.monitor.axis_state[channel_axes] == int(AxisState.ACTIVE)))
        result = self.gripper.request(on, self.machine.state, self.machine.sends_setpoints, axes_active, now)
        self._event(OK if result.ok else WARN, f"suction {'on' if on else 'off'}: {result.reason}")
        return result, self.gripper.frames_due(now)

    def report_bus_error(self, channel: int, message: str, now: float) -> None:
        self.channel_stats[channel]["bus_errors"] += 1
        self.bus_down[channel] = message
        name = self.layout.channels[channel].name
        self._fault(FaultKind.BUS_ERROR, name, f"bus error on {name}: {message}", now)

    def report_bus_reopened(self, channel: int, now: float) -> None:
        self.channel_stats[channel]["reopens"] += 1
        self.bus_down[channel] = None
        self.monitor.bus_reopened(channel, now)
        self._event(OK, f"bus {self.layout.channels[channel].name} reopened")

    # Periodic ----------------------------------------------------------------------------
    def tick(self, now: float) -> list[OutFrame]:
        """Supervise (boot, heartbeat, feedback timeouts, watchdog), advance the state machine,
        and return the due frames (control/heartbeat, e-stop repeats, gripper, pending set-points)."""
        self.monitor.supervise(now, self.bus_down)
        if self.gripper is not None:
            since = self.monitor.alive_since(self.gripper.channel, now)
            if since is not None and self.bus_down[self.gripper.channel] is None:
                self.gripper.supervise(now, since)
        fresh = now - self.last_command_time <= self.config.effective_command_timeout
        transition = self.machine.update(now, self.monitor.axes_holding(), fresh, self._activation_ok(fresh))
        if transition is not None:
            self._event(WARN if transition.cause in (Cause.WATCHDOG, Cause.FAULT) else OK, transition.reason)
            if transition.cause == Cause.WATCHDOG:
                self.stats["watchdog_trips"] += 1
                self.watchdog_tripped_at = now
            if transition.cause == Cause.ACTIVATED:
                self.episodes.end(ACTIVATION_REFUSED, "activation: set-points near the measured extensions")
        if not self.machine.wants_activation:
            self.episodes.end(ACTIVATION_REFUSED, f"activation no longer pending ({self.machine.label})")
        frames = self._control_frames_if_changed(now)
        if now >= self.next_heartbeat:
            frames += self.control_frames(now)
        if self.machine.state == DriverState.ESTOP and now >= self.next_estop:
            self.next_estop = max(self.next_estop + self.config.heartbeat_period, now)
            frames += [self._encode(k, "PC_EStop", {"estop": 1}) for k in range(len(self.layout.channels))]
        if self.gripper is not None:
            frames += self.gripper.frames_due(now)
        if self.scheduler.pending:
            frames += self._release_setpoints(now)
        return frames

    def _activation_ok(self, fresh: bool) -> bool:
        """HOLD -> ACTIVE only when armed and the latest set-points are near the measured extensions.

        Evaluated (and a refusal reported, once per episode) only while an activation is pending."""
        latest = self.scheduler.latest
        if not (self.machine.wants_activation and fresh) or latest is None or np.any(np.isnan(self.monitor.extension)):
            return False
        error = np.abs(latest.extension - self.monitor.extension)
        worst = int(np.argmax(error))
        if error[worst] > self.config.max_activation_error:
            self.stats["activation_refused"] += 1
            self.episodes.begin(
                ACTIVATION_REFUSED,
                f"activation refused: {self.robot.cylinder_names[worst]} set-point is {error[worst]:.4f} m from "
                f"its measured extension (max_activation_error {self.config.max_activation_error} m)",
            )
            return False
        return True

    def _release_setpoints(self, now: float) -> list[OutFrame]:
        if not self.machine.sends_setpoints:
            return []
        frames = self.scheduler.release(now)
        if frames:
            self.stats["setpoint_cycles"] += 1
        return frames

    def _control_frames_if_changed(self, now: float) -> list[OutFrame]:
        if int(self.machine.device_command) != self.last_device_command:
            return self.control_frames(now)
        return []

    def control_frames(self, now: float) -> list[OutFrame]:
        """PC_Control (the device command and the PC heartbeat) on every channel, now."""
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
        return self.monitor.has_complete_feedback()

    def joint_feedback(self) -> JointFeedback | None:
        """Joint state from the latest feedback, or None until every cylinder has reported."""
        cache = self._joint_feedback_cache
        if cache is not None and cache[0] == self.monitor.version:
            return cache[1]
        result = None
        if self.has_complete_feedback():
            try:
                m = self.monitor
                result = self.mapping.compute_joint_feedback(m.extension, m.velocity, m.pressure_a, m.pressure_b)
            except ModelError as error:
                self.stats["feedback_mapping_errors"] += 1
                self.last_rejection = f"feedback mapping failed: {error}"
                return None  # not cached: counted once per call, as before
        self._joint_feedback_cache = (self.monitor.version, result)
        return result

    def status(self, now: float) -> StatusSnapshot:
        m = self.machine
        return StatusSnapshot(
            m.state,
            m.active,
            m.enable_required,
            tuple(m.faults),
            tuple(c.name for c in self.layout.channels),
            tuple(self.monitor.controller_state),
            self.gripper.status(now) if self.gripper is not None else None,
        )

    def diagnostics(self, now: float) -> list[DiagnosticEntry]:
        return build_diagnostics(self, now)

    def count_sent(self, channel: int, frames: int = 1) -> None:
        self.channel_stats[channel]["tx"] += frames

    def _fault(self, kind: FaultKind, source: str, detail: str, now: float) -> None:
        if kind == FaultKind.AXIS_FAULT and self.machine.state == DriverState.ESTOP:
            return  # the axes' FAULT is the e-stop's own consequence (cylinder_states shows it)
        fault = Fault(kind, source, detail, now)
        if self.machine.raise_fault(fault, now):
            self._event(ERROR, f"FAULT {fault.describe()}")

    def _event(self, level: int, text: str) -> None:
        self.events.append((level, text))
