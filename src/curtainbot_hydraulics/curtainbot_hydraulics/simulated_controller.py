"""A simulated motion controller: the other side of the protocol, for the mock bus.

It speaks every frame of config/curtainbot.dbc the way the real controller does - one
controller per channel, heartbeat, PC heartbeat supervision, CiA 408 axis states with HOLD
on a latched hold set-point, e-stop, fault reset, EMCY, per-axis feedback and round-robin
diagnostics at their own rates - and it drives the `ServoValveModel` (loops, spools,
chamber pressures) against a mechanical plant:

- standalone, a `RodPlant` (each rod a mass with a load) that `advance` integrates;
- inside a physics simulation (MuJoCo), no plant: the simulation writes the
  measured extensions and velocities with `set_measurement` before `advance` and applies
  `force` to its joints after.

Pure Python: frames in (`receive`), frames out (`advance`), no bus and no ROS; a runner
moves the frames (simulated_machine.py). Fault injection for tests: `faults`.

HOLD keeps the loads: entering HOLD from ACTIVE latches, with the position, the force
feed-forward of the axis's last ACTIVE set-point (POSITION_FORCE_FF) and keeps applying it.
The position loops alone carry a load only through a position error: a tripod with the
panel held, left to them, drifted 88 mm (base) as the loads moved between the legs.

The vacuum gripper (simulated_gripper.py) runs on the channel of the manipulator's
cylinders: PC_Gripper in, MC_Gripper out every `gripper_period`, an EMCY VACUUM_LOW when
its vacuum alarm rises. The physics sets `gripper.panel_present`.
"""

from __future__ import annotations

import math
from collections import Counter, deque
from dataclasses import dataclass, field

import numpy as np

from curtainbot_hydraulics.bus_layout import BusLayout
from curtainbot_hydraulics.codec import BatchCodec, Codec
from curtainbot_hydraulics.exceptions import CodecError
from curtainbot_hydraulics.protocol import (
    CONTROLLER_AXIS,
    COUNTER_MODULO,
    FEEDBACK_BASE_ID,
    GRIPPER_COMMAND_ID,
    SETPOINT_BASE_ID,
    AxisState,
    DeviceCommand,
    FaultCode,
    SetpointMode,
    SuctionCommand,
)
from curtainbot_hydraulics.servo_valve_model import RodPlant, ServoParameters, ServoValveModel
from curtainbot_hydraulics.simulated_gripper import GripperParameters, SimulatedGripper
from curtainbot_model.config import RobotConfig

Frame = tuple[int, int, bytes]  # (channel, frame ID, payload)
# Plain ints of the states and commands for the hot paths' numpy comparisons (an IntEnum
# member costs a class-attribute lookup and a conversion on every use).
_INIT, _DISABLED, _HOLD, _ACTIVE, _FAULT_REACTION, _FAULT = (int(s) for s in AxisState)
_CMD_DISABLE, _CMD_HOLD, _CMD_ACTIVE = (int(c) for c in DeviceCommand)
# The feedback signals' ranges (position, velocity, pressure A, pressure B), as _feedback_frame clips them.
_FEEDBACK_LOW = np.array([[0.0], [-0.4096], [0.0], [0.0]])
_FEEDBACK_HIGH = np.array([[0.65535], [0.4092], [2e4 * 2047], [2e4 * 2047]])


@dataclass
class FaultInjection:
    """What the simulated controller does wrong, for tests. All off by default."""

    drop_probability: float = 0.0  # each outgoing frame is dropped with this probability
    delay: float = 0.0  # [s] outgoing frames are held this long
    heartbeat_loss: bool = False  # stop sending MC_Heartbeat
    bus_off: bool = False  # neither send nor receive anything
    freeze_feedback_counter: bool = False  # feedback frames keep the same counter (stale)
    corrupt_checksum: bool = False  # feedback frames carry a wrong checksum
    vacuum_leak: bool = False  # the gripper's cup leaks (the vacuum falls below the hold threshold)
    channels: tuple[int, ...] | None = None  # the channels affected; None: all


@dataclass
class ControllerTiming:
    feedback_rate: float = 200.0  # [Hz] per axis
    heartbeat_period: float = 0.02  # [s]
    diag_period: float = 0.02  # [s]
    pc_heartbeat_timeout: float = 0.1  # [s] PC_Control missing this long -> axes FAULT (holding)
    setpoint_timeout: float = 0.05  # [s] no PC_Setpoint in ACTIVE this long -> HOLD
    boot_time: float = 0.05  # [s] INIT -> DISABLED
    physics_step: float = 0.0025  # [s] stable to about 4 ms with the default masses
    emcy_min_interval: float = 0.02  # [s] per channel
    gripper_period: float = 0.01  # [s] MC_Gripper


@dataclass
class _ChannelState:
    command: int = int(DeviceCommand.DISABLE)
    fault_reset: bool = False
    last_pc_heartbeat: float | None = None
    pc_lost: bool = False
    next_feedback: float = 0.0
    next_heartbeat: float = 0.0
    next_diag: float = 0.0
    diag_cursor: int = 0
    emcy_queue: deque = field(default_factory=deque)
    next_emcy: float = 0.0
    next_gripper: float = 0.0


class SimulatedMotionController:
    """The motion controllers of every channel of `layout`, with their cylinders."""

    def __init__(
        self,
        robot: RobotConfig,
        codec: Codec,
        layout: BusLayout,
        initial_extension: np.ndarray | None = None,
        plant: RodPlant | str | None = "rod",
        timing: ControllerTiming | None = None,
        servo: ServoParameters | None = None,
        load_force: np.ndarray | float = 0.0,
        seed: int = 0,
        gripper: GripperParameters | None = None,
    ) -> None:
        self.robot = robot
        self.codec = codec
        self.layout = layout
        self.timing = timing or ControllerTiming()
        specs = robot.cylinders
        n = len(specs)
        self.n = n
        self.names = robot.cylinder_names
        self.stroke = np.array([s.stroke for s in specs])
        extension = 0.5 * self.stroke if initial_extension is None else np.asarray(initial_extension, dtype=float)
        self.servo = ServoValveModel(specs, servo)
        self.servo.preload(np.broadcast_to(np.asarray(load_force, dtype=float), (n,)))
        self.plant = RodPlant(self.stroke, extension, load_force=load_force) if plant == "rod" else plant
        self.extension = extension.copy()  # measured [m]
        self.velocity = np.zeros(n)  # measured [m/s]
        self.channel_of = np.array([layout.channel_of(i) for i in range(n)])
        self.state = np.full(n, int(AxisState.INIT))
        self.fault_code = np.zeros(n, dtype=int)
        self.hold_extension = extension.copy()
        self.target_extension = extension.copy()
        self.target_velocity = np.zeros(n)
        self.force_ff = np.full(n, np.nan)
        self.hold_force = np.full(n, np.nan)  # force feed-forward latched at HOLD entry [N]
        self.force_limit = np.full(n, np.inf)
        self.last_setpoint = np.full(n, -math.inf)
        self.spool_command = np.zeros(n)
        self.channels = [_ChannelState() for _ in layout.channels]
        self.time = 0.0
        self.faults = FaultInjection()
        self.stats: Counter[str] = Counter()
        self.estopped = False
        self._tx_counter: dict[tuple[int, int], int] = {}
        self._delayed: deque[tuple[float, Frame]] = deque()
        self._rng = np.random.default_rng(seed)
        self._feedback_names = [f"MC_Feedback_{name}" for name in self.names]
        # Feedback encoded, and set-points decoded, one numpy pass per channel / batch.
        self._feedback_codec = BatchCodec(codec, self._feedback_names)
        self._setpoint_codec = BatchCodec(codec, [f"PC_Setpoint_{name}" for name in self.names])
        self._feedback_counter = np.zeros(n, dtype=np.int64)
        self._feedback_table: np.ndarray | None = None  # clipped feedback values of this advance
        self._due_feedback: dict[int, list[Frame]] = {}
        self._axes = [np.flatnonzero(self.channel_of == k) for k in range(len(layout.channels))]
        self._supply = float(np.clip(robot.cylinders[0].supply_pressure, 0.0, 5.115e7)) if n else 0.0
        # The gripper sits on the channel of the manipulator's cylinders (none without them).
        manipulator = [i for i, name in enumerate(self.names) if name.startswith("manip_")]
        self.gripper_channel: int | None = int(self.channel_of[manipulator[0]]) if manipulator else None
        self.gripper = SimulatedGripper(gripper) if manipulator else None
        self._vacuum_alarm = False

    # Mechanical coupling -------------------------------------------------------------------
    @property
    def force(self) -> np.ndarray:
        """Piston forces [N] to apply to the mechanism (positive pushes)."""
        return self.servo.force

    def set_measurement(self, extension: np.ndarray, velocity: np.ndarray) -> None:
        """The measured extension [m] and velocity [m/s] (from the physics simulation)."""
        self.extension = np.asarray(extension, dtype=float).copy()
        self.velocity = np.asarray(velocity, dtype=float).copy()

    # Fault injection -----------------------------------------------------------------------
    def inject_axis_fault(self, axis: int, code: FaultCode = FaultCode.POSITION_SENSOR) -> None:
        """The axis faults (e.g. a position sensor): it goes to FAULT and reports an EMCY."""
        self._fault_axis(axis, code)

    def inject_vacuum_leak(self, leak: bool = True) -> None:
        """The gripper's cup leaks (True) or seals again (False): `faults.vacuum_leak`."""
        self.faults.vacuum_leak = leak

    def _affected(self, channel: int) -> bool:
        return self.faults.channels is None or channel in self.faults.channels

    # Receive -------------------------------------------------------------------------------
    def receive(self, channel: int, frame_id: int, data: bytes) -> None:
        """A frame from the PC; bad frames are counted and ignored, as on the board."""
        if self.faults.bus_off and self._affected(channel):
            return
        try:
            frame = self.codec.decode(frame_id, data)
        except CodecError:
            self.stats["rx_errors"] += 1
            return
        ch = self.channels[channel]
        s = frame.signals
        if frame.name == "PC_Control":
            ch.last_pc_heartbeat = self.time
            ch.pc_lost = False
            reset = bool(s["fault_reset"])
            if reset and not ch.fault_reset:
                self._fault_reset(channel)
            ch.fault_reset = reset
            ch.command = int(s["command"])
        elif frame.name == "PC_EStop":
            if s["estop"]:
                self._estop()
        elif frame_id == GRIPPER_COMMAND_ID:
            if channel != self.gripper_channel or self.gripper is None:
                self.stats["rx_errors"] += 1
                return
            obeyed = self.gripper.command(int(s["suction"]) == SuctionCommand.ON, self.release_allowed())
            self.stats["gripper_commands" if obeyed else "gripper_refused"] += 1
        elif SETPOINT_BASE_ID <= frame_id < SETPOINT_BASE_ID + self.n:
            i = frame_id - SETPOINT_BASE_ID
            if self.channel_of[i] != channel:
                self.stats["rx_errors"] += 1
                return
            self.last_setpoint[i] = self.time
            self.stats["setpoints"] += 1
            if self.state[i] == AxisState.ACTIVE:
                mode = int(s["mode"])
                self.target_extension[i] = s["position"]
                self.target_velocity[i] = s["velocity"]
                self.force_ff[i] = s["force"] if mode == SetpointMode.POSITION_FORCE_FF else math.nan
                self.force_limit[i] = abs(s["force"]) if mode == SetpointMode.POSITION_FORCE_LIMIT else math.inf
        else:
            self.stats["unexpected"] += 1

    def receive_frames(self, frames) -> None:
        """`receive` for each (channel, frame ID, data) in order, with runs of set-points batched.

        A run of consecutive set-point frames with no cylinder twice is decoded and applied
        in one numpy pass (the same result as one by one); anything else goes to `receive`.
        """
        run: list = []
        seen: set[int] = set()
        low, high, size = SETPOINT_BASE_ID, SETPOINT_BASE_ID + self.n, self._setpoint_codec.length
        for frame in frames:
            frame_id = frame[1]
            if low <= frame_id < high and len(frame[2]) == size:
                if frame_id in seen:
                    self._receive_setpoints(run)
                    run, seen = [], set()
                run.append(frame)
                seen.add(frame_id)
                continue
            if run:
                self._receive_setpoints(run)
                run, seen = [], set()
            self.receive(frame[0], frame_id, frame[2])
        if run:
            self._receive_setpoints(run)

    def _receive_setpoints(self, run: list) -> None:
        channels = np.array([f[0] for f in run])
        if self.faults.bus_off:
            keep = np.array([not self._affected(int(c)) for c in channels])
            run = [f for f, k in zip(run, keep, strict=True) if k]
            channels = channels[keep]
            if not run:
                return
        index = np.array([f[1] for f in run]) - SETPOINT_BASE_ID
        valid, s, _ = self._setpoint_codec.decode(index, [f[2] for f in run])
        mode = s["mode"].astype(int)
        if not valid.all():
            for channel, frame_id, data in run:
                self.receive(channel, frame_id, data)
            return
        own = self.channel_of[index] == channels
        self.stats["rx_errors"] += int(np.count_nonzero(~own))
        axes = index[own]
        self.last_setpoint[axes] = self.time
        self.stats["setpoints"] += len(axes)
        active = own & (self.state[index] == _ACTIVE)
        if active.any():
            axes = index[active]
            force, mode = s["force"][active], mode[active]
            self.target_extension[axes] = s["position"][active]
            self.target_velocity[axes] = s["velocity"][active]
            self.force_ff[axes] = np.where(mode == SetpointMode.POSITION_FORCE_FF, force, math.nan)
            self.force_limit[axes] = np.where(mode == SetpointMode.POSITION_FORCE_LIMIT, np.abs(force), math.inf)

    def release_allowed(self) -> bool:
        """The gripper may vent: every axis of its channel ACTIVE, the PC heartbeat alive, no e-stop."""
        if self.gripper_channel is None or self.estopped:
            return False
        ch = self.channels[self.gripper_channel]
        alive = (
            ch.last_pc_heartbeat is not None
            and not ch.pc_lost
            and self.time - ch.last_pc_heartbeat <= self.timing.pc_heartbeat_timeout
        )
        return alive and bool(np.all(self.state[self._axes[self.gripper_channel]] == _ACTIVE))

    # Step ----------------------------------------------------------------------------------
    def advance(self, dt: float) -> list[Frame]:
        """Run the controllers and the hydraulics for dt [s]; return the frames they send."""
        frames: list[Frame] = []
        steps = max(1, math.ceil(dt / self.timing.physics_step - 1e-9))
        h = dt / steps
        self._update_states()
        for _ in range(steps):
            if self.plant is not None:
                self.extension, self.velocity = self.plant.extension, self.plant.velocity
            self._step_servo(h)
            if self.plant is not None:
                self.plant.step(self.servo.force, h)
                self.extension, self.velocity = self.plant.extension, self.plant.velocity
            if self.gripper is not None:
                self.gripper.leak = self.faults.vacuum_leak
                self.gripper.step(h)
        self.time += dt
        self._supervise_vacuum()
        self._feedback_table = None
        due = [k for k, ch in enumerate(self.channels) if self.time >= ch.next_feedback]
        self._due_feedback = self._feedback_batch(due) if due else {}
        for k in range(len(self.layout.channels)):
            frames += self._channel_frames(k)
        return self._apply_faults(frames)

    def _step_servo(self, h: float) -> None:
        state = self.state
        active = state == _ACTIVE
        holding = (state == _HOLD) | (state == _FAULT) | (state == _FAULT_REACTION)
        holding &= not self.estopped
        target = np.where(active, self.target_extension, self.hold_extension)
        target_velocity = np.where(active, self.target_velocity, 0.0)
        force_ff = np.where(active, self.force_ff, np.where(state == _HOLD, self.hold_force, np.nan))
        force_limit = np.where(active, self.force_limit, np.inf)
        self.spool_command = self.servo.spool_command(
            self.extension, self.velocity, target, target_velocity, force_ff, force_limit, active | holding
        )
        self.servo.step(h, self.spool_command, self.extension, self.velocity)

    def _update_states(self) -> None:
        t = self.timing
        if self.time >= t.boot_time:
            self.state[self.state == _INIT] = _DISABLED
        for k, ch in enumerate(self.channels):
            axes = self._axes[k]
            if (
                ch.last_pc_heartbeat is not None
                and not ch.pc_lost
                and self.time - ch.last_pc_heartbeat > t.pc_heartbeat_timeout
            ):
                ch.pc_lost = True
                for i in axes:
                    if self.state[i] in (AxisState.HOLD, AxisState.ACTIVE, AxisState.DISABLED):
                        self._fault_axis(int(i), FaultCode.PC_HEARTBEAT_LOST, report=False)
                self._queue_emcy(k, CONTROLLER_AXIS, FaultCode.PC_HEARTBEAT_LOST, AxisState.FAULT)
        # Per axis, one transition (as a loop over the axes would take them), all axes at once,
        # under the command of its channel (none where the PC heartbeat is lost).
        live = np.array([not ch.pc_lost for ch in self.channels])
        if not live.any():
            return
        command = np.array([ch.command for ch in self.channels])[self.channel_of]
        on = live[self.channel_of]
        state = self.state.copy()
        active = state == _ACTIVE
        disable = on & (command == _CMD_DISABLE)
        hold = on & (command == _CMD_HOLD)
        activate = on & (command == _CMD_ACTIVE)
        disabled = disable & ((state == _HOLD) | active)
        self.state[disabled] = _DISABLED
        self.force_ff[disabled] = np.nan  # a later HOLD from DISABLED carries no stale load
        self._enter_hold(np.flatnonzero((hold | activate) & (state == AxisState.DISABLED)))  # ACTIVE through HOLD only
        self._enter_hold(np.flatnonzero(hold & active))
        activated = np.flatnonzero(activate & (state == _HOLD))
        if activated.size:
            self.state[activated] = _ACTIVE
            self.target_extension[activated] = self.hold_extension[activated]
            self.target_velocity[activated] = 0.0
            self.force_ff[activated] = self.hold_force[activated]
            self.last_setpoint[activated] = self.time
        others = on & ~disable & ~hold
        timed_out = np.flatnonzero(others & active & (self.time - self.last_setpoint > t.setpoint_timeout))
        if timed_out.size:
            self._enter_hold(timed_out)
            self.stats["setpoint_timeouts"] += int(timed_out.size)

    def _enter_hold(self, i: int | np.ndarray) -> None:
        """HOLD on the position at entry and the force feed-forward the axis carried (NaN from DISABLED)."""
        self.hold_force[i] = np.where(self.state[i] == _ACTIVE, self.force_ff[i], np.nan)
        self.state[i] = AxisState.HOLD
        self.hold_extension[i] = self.extension[i]

    def _supervise_vacuum(self) -> None:
        """An EMCY VACUUM_LOW on the gripper's channel when its vacuum alarm rises."""
        if self.gripper is None:
            return
        alarm = self.gripper.vacuum_alarm
        if alarm and not self._vacuum_alarm:
            k = self.gripper_channel
            state = AxisState(int(np.min(self.state[self._axes[k]])))
            self._queue_emcy(k, CONTROLLER_AXIS, FaultCode.VACUUM_LOW, state)
            self.stats["vacuum_alarms"] += 1
        self._vacuum_alarm = alarm

    def _fault_axis(self, i: int, code: FaultCode, report: bool = True) -> None:
        if self.state[i] != AxisState.FAULT:
            self.hold_extension[i] = self.extension[i]
        self.state[i] = AxisState.FAULT
        self.fault_code[i] = int(code)
        if report:
            self._queue_emcy(int(self.channel_of[i]), i, code, AxisState.FAULT)

    def _estop(self) -> None:
        if not self.estopped:
            self.estopped = True
            for i in range(self.n):
                self._fault_axis(i, FaultCode.ESTOP, report=False)
            for k in range(len(self.channels)):
                self._queue_emcy(k, CONTROLLER_AXIS, FaultCode.ESTOP, AxisState.FAULT)

    def _fault_reset(self, channel: int) -> None:
        axes = np.flatnonzero(self.channel_of == channel)
        faulted = axes[self.state[axes] == AxisState.FAULT]
        self.state[faulted] = AxisState.DISABLED
        self.fault_code[faulted] = 0
        if not np.any(self.state == AxisState.FAULT):
            self.estopped = False

    def _queue_emcy(self, channel: int, axis: int, code: FaultCode, state: AxisState) -> None:
        self.channels[channel].emcy_queue.append((axis, int(code), int(state)))

    # Transmit ------------------------------------------------------------------------------
    def _encode(self, channel: int, name: str, values: dict[str, float], freeze: bool = False) -> Frame:
        frame_id = self.codec.frame_id(name)
        key = (channel, frame_id)
        counter = self._tx_counter.get(key, 0)
        if not freeze:
            counter = (counter + 1) % COUNTER_MODULO
        self._tx_counter[key] = counter
        return channel, frame_id, self.codec.encode(name, values, counter)

    def _channel_frames(self, k: int) -> list[Frame]:
        ch = self.channels[k]
        t = self.timing
        frames: list[Frame] = []
        axes = self._axes[k]
        if ch.emcy_queue and self.time >= ch.next_emcy:
            axis, code, state = ch.emcy_queue.popleft()
            frames.append(
                self._encode(k, "MC_Emcy", {"axis": axis, "fault_code": code, "axis_state": state, "error_register": 1})
            )
            ch.next_emcy = self.time + t.emcy_min_interval
        if self.time >= ch.next_heartbeat:
            ch.next_heartbeat = max(ch.next_heartbeat + t.heartbeat_period, self.time)
            if not (self.faults.heartbeat_loss and self._affected(k)):
                frames.append(
                    self._encode(
                        k,
                        "MC_Heartbeat",
                        {
                            "mc_state": float(np.min(self.state[axes])),
                            "channel": k % 8,
                            "supply_pressure": self._supply,
                        },
                    )
                )
        if self.time >= ch.next_feedback:
            ch.next_feedback = max(ch.next_feedback + 1.0 / t.feedback_rate, self.time)
            frames += self._due_feedback[k]
        if k == self.gripper_channel and self.time >= ch.next_gripper:
            ch.next_gripper = max(ch.next_gripper + t.gripper_period, self.time)
            g = self.gripper
            frames.append(
                self._encode(
                    k,
                    "MC_Gripper",
                    {
                        "vacuum": float(np.clip(g.vacuum, 0.0, 102300.0)),
                        "suction_on": int(g.suction_on),
                        "panel_present": int(g.panel_present),
                        "vacuum_alarm": int(g.vacuum_alarm),
                    },
                )
            )
        if self.time >= ch.next_diag and axes.size:
            ch.next_diag = max(ch.next_diag + t.diag_period, self.time)
            i = int(axes[ch.diag_cursor % axes.size])
            ch.diag_cursor += 1
            frames.append(
                self._encode(
                    k,
                    "MC_Diag",
                    {
                        "axis": i,
                        "valve_command": float(np.clip(100.0 * self.servo.spool[i], -102.4, 102.2)),
                        "fault_code": int(self.fault_code[i]),
                        "axis_state": int(self.state[i]),
                    },
                )
            )
        return frames

    def _feedback_frames(self, k: int, axes: np.ndarray) -> list[Frame]:
        """The feedback frames of channel k's axes (as `_feedback_frame` each)."""
        return self._feedback_batch([k])[k] if axes.size else []

    def _feedback_batch(self, channels: list[int]) -> dict[int, list[Frame]]:
        """The feedback frames of every axis of `channels`, encoded in one pass, per channel."""
        if self._feedback_table is None:  # every axis at once, once per advance
            table = np.stack((self.extension, self.velocity, self.servo.pressure_a, self.servo.pressure_b))
            self._feedback_table = np.minimum(np.maximum(table, _FEEDBACK_LOW), _FEEDBACK_HIGH)
        axes = np.concatenate([self._axes[k] for k in channels])
        if not axes.size:
            return {k: [] for k in channels}
        f = self.faults
        frozen = [k for k in channels if f.freeze_feedback_counter and self._affected(k)]
        counting = axes if not frozen else axes[~np.isin(self.channel_of[axes], frozen)]
        self._feedback_counter[counting] = (self._feedback_counter[counting] + 1) % COUNTER_MODULO
        table = self._feedback_table[:, axes]
        values = {
            "position": table[0],
            "velocity": table[1],
            "pressure_a": table[2],
            "pressure_b": table[3],
            "axis_state": self.state[axes],
        }
        payloads = self._feedback_codec.encode(values, self._feedback_counter[axes], axes)
        ids = self._feedback_codec.frame_ids[axes].tolist()
        out: dict[int, list[Frame]] = {}
        start = 0
        for k in channels:
            size = self._axes[k].size
            frames = [
                (k, frame_id, data)
                for frame_id, data in zip(ids[start : start + size], payloads[start : start + size], strict=True)
            ]
            if f.corrupt_checksum and self._affected(k):
                frames = [(c, i, data[:-1] + bytes(((data[-1] ^ 0x5A),))) for c, i, data in frames]
            out[k] = frames
            start += size
        return out

    def _feedback_frame(self, k: int, i: int) -> Frame:
        pa_max = 2e4 * 2047
        values = {
            "position": float(np.clip(self.extension[i], 0.0, 0.65535)),
            "velocity": float(np.clip(self.velocity[i], -0.4096, 0.4092)),
            "pressure_a": float(np.clip(self.servo.pressure_a[i], 0.0, pa_max)),
            "pressure_b": float(np.clip(self.servo.pressure_b[i], 0.0, pa_max)),
            "axis_state": int(self.state[i]),
        }
        if not (self.faults.freeze_feedback_counter and self._affected(k)):
            self._feedback_counter[i] = (self._feedback_counter[i] + 1) % COUNTER_MODULO
        channel = k
        frame_id = self.codec.frame_id(self._feedback_names[i])
        data = self.codec.encode(self._feedback_names[i], values, int(self._feedback_counter[i]))
        if self.faults.corrupt_checksum and self._affected(k):
            data = data[:-1] + bytes(((data[-1] ^ 0x5A),))
        return channel, frame_id, data

    def _apply_faults(self, frames: list[Frame]) -> list[Frame]:
        f = self.faults
        out: list[Frame] = []
        for frame in frames:
            affected = self._affected(frame[0])
            if affected and f.bus_off:
                continue
            if affected and f.drop_probability > 0.0 and self._rng.random() < f.drop_probability:
                self.stats["dropped"] += 1
                continue
            if affected and f.delay > 0.0:
                self._delayed.append((self.time + f.delay, frame))
                continue
            out.append(frame)
        while self._delayed and self._delayed[0][0] <= self.time:
            out.append(self._delayed.popleft()[1])
        self.stats["tx"] += len(out)
        return out

    # Observation ---------------------------------------------------------------------------
    def axis_states(self) -> list[AxisState]:
        return [AxisState(int(s)) for s in self.state]

    def is_feedback_id(self, frame_id: int) -> bool:
        return FEEDBACK_BASE_ID <= frame_id < FEEDBACK_BASE_ID + self.n
