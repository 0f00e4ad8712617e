"""Worst-case and typical CAN bus load per channel, computed from the database.

Classic CAN (ISO 11898-1), standard 11-bit IDs, s data bytes: of the frame's 34 + 8s bits
from SOF to the end of the CRC, bit stuffing can add at most floor((34 + 8s - 1) / 4)
bits; 13 more bits (CRC delimiter, ACK slot and delimiter, 7-bit EOF, 3-bit interframe
space) are never stuffed (Davis, Burns, Bril, Lukkien, "Controller Area Network (CAN)
schedulability analysis: refuted, revisited and revised", Real-Time Systems 35, 2007):

    C_classic(s) = 47 + 8s + floor((33 + 8s) / 4) bits   (135 bits for 8 bytes)

CAN FD (ISO 11898-1:2015) with bit-rate switching: the arbitration phase (SOF, ID, RRS,
IDE, FDF, res, BRS: 17 bits, with up to 4 stuff bits) and the tail (CRC delimiter, ACK,
EOF, IFS: 13 bits) run at the nominal bitrate; ESI, DLC and the data (5 + 8s bits, with
the rest of the dynamic stuff bits of the SOF..data region), the 4-bit stuff count and the
CRC (17 bits up to 16 bytes, else 21) with its fixed stuff bits (6, resp. 7) run at the
data bitrate.

"Typical" load stuffs actual encoded frames bit by bit (with the real CRC-15 for classic
frames), averaged over the 16 values of the rolling counter; it counts the cyclic frames
only (no faults, no e-stop). Worst case counts every frame at its highest rate: cyclic
frames at their cycle time, event frames (e-stop, EMCY) at their minimum interval.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from cantools.database.can import Database, Message

from curtainbot_hydraulics.bus_layout import BusLayout, ChannelSpec, gripper_channel
from curtainbot_hydraulics.exceptions import HydraulicsConfigError
from curtainbot_hydraulics.protocol import (
    COUNTER_MODULO,
    FEEDBACK_BASE_ID,
    GRIPPER_COMMAND_ID,
    GRIPPER_FEEDBACK_ID,
    SETPOINT_BASE_ID,
)

CLASSIC_TAIL_BITS = 13  # CRC delimiter, ACK slot, ACK delimiter, EOF (7), interframe space (3)
FD_ARBITRATION_BITS = 17  # SOF, 11-bit ID, RRS, IDE, FDF, res, BRS
FD_DATA_LENGTHS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64)


def fd_payload_length(length: int) -> int:
    """The smallest CAN FD data length code's size that holds `length` bytes."""
    for size in FD_DATA_LENGTHS:
        if size >= length:
            return size
    raise HydraulicsConfigError(f"{length} bytes do not fit a CAN FD frame (at most 64)")


def classic_worst_case_bits(length: int) -> int:
    """Worst-case bits of a classic standard-ID data frame with `length` bytes (incl. interframe space)."""
    if not 0 <= length <= 8:
        raise HydraulicsConfigError(f"a classic CAN frame has 0..8 data bytes, not {length}")
    stuffed_region = 34 + 8 * length
    return stuffed_region + CLASSIC_TAIL_BITS + (stuffed_region - 1) // 4


def fd_worst_case_bits(length: int) -> tuple[int, int]:
    """Worst-case (nominal-rate bits, data-rate bits) of a CAN FD standard-ID frame with `length` bytes."""
    size = fd_payload_length(length)
    dynamic_region = FD_ARBITRATION_BITS + 5 + 8 * size  # SOF .. last data bit
    stuff_total = (dynamic_region - 1) // 4
    stuff_arbitration = (FD_ARBITRATION_BITS - 1) // 4
    crc_bits, fixed_stuff = (17, 6) if size <= 16 else (21, 7)
    nominal = FD_ARBITRATION_BITS + stuff_arbitration + CLASSIC_TAIL_BITS
    data = 5 + 8 * size + (stuff_total - stuff_arbitration) + 4 + crc_bits + fixed_stuff
    return nominal, data


def frame_time(length: int, channel: ChannelSpec) -> float:
    """Worst-case transmission time [s] of one frame with `length` bytes on `channel`."""
    if channel.fd:
        nominal, data = fd_worst_case_bits(length)
        return nominal / channel.bitrate + data / channel.effective_data_bitrate
    return classic_worst_case_bits(length) / channel.bitrate


# Exact bit streams (for the typical load and as the reference of the worst-case bounds) ----
def _bits(value: int, width: int) -> list[int]:
    return [(value >> (width - 1 - k)) & 1 for k in range(width)]


def crc15_can(bits: Sequence[int]) -> int:
    """The CAN CRC-15 (polynomial 0x4599) of a bit sequence (SOF .. last data bit)."""
    crc = 0
    for bit in bits:
        feedback = bit ^ ((crc >> 14) & 1)
        crc = (crc << 1) & 0x7FFF
        if feedback:
            crc ^= 0x4599
    return crc


def count_stuff_bits(bits: Sequence[int]) -> int:
    """Stuff bits a transmitter inserts into `bits` (one after every 5 equal bits, stuff bits included)."""
    stuffed = 0
    run_bit, run = -1, 0
    for bit in bits:
        if bit == run_bit:
            run += 1
        else:
            run_bit, run = bit, 1
        if run == 5:
            stuffed += 1
            run_bit, run = 1 - bit, 1  # the complementary stuff bit starts a new run
    return stuffed


def classic_frame_bits(frame_id: int, data: bytes) -> int:
    """Exact bits on the wire of a classic standard-ID data frame (incl. stuffing and interframe space)."""
    header = [0, *_bits(frame_id, 11), 0, 0, 0, *_bits(len(data), 4)]  # SOF, ID, RTR, IDE, r0, DLC
    body = header + [bit for byte in data for bit in _bits(byte, 8)]
    stuffed_region = body + _bits(crc15_can(body), 15)
    return len(stuffed_region) + count_stuff_bits(stuffed_region) + CLASSIC_TAIL_BITS


def fd_frame_bits(frame_id: int, data: bytes) -> tuple[int, int]:
    """Exact (nominal-rate, data-rate) bits of a CAN FD frame with bit-rate switch."""
    size = fd_payload_length(len(data))
    padded = bytes(data) + bytes(size - len(data))
    dlc = FD_DATA_LENGTHS.index(size)
    arbitration = [0, *_bits(frame_id, 11), 0, 0, 1, 0, 1]  # SOF, ID, RRS, IDE, FDF, res, BRS
    data_phase = [0, *_bits(dlc, 4)] + [bit for byte in padded for bit in _bits(byte, 8)]  # ESI, DLC, data
    stuff_arbitration = count_stuff_bits(arbitration)
    stuff_total = count_stuff_bits(arbitration + data_phase)
    crc_bits, fixed_stuff = (17, 6) if size <= 16 else (21, 7)
    nominal = len(arbitration) + stuff_arbitration + CLASSIC_TAIL_BITS
    data_bits = len(data_phase) + (stuff_total - stuff_arbitration) + 4 + crc_bits + fixed_stuff
    return nominal, data_bits


def exact_frame_time(frame_id: int, data: bytes, channel: ChannelSpec) -> float:
    """Exact transmission time [s] of this frame on `channel`."""
    if channel.fd:
        nominal, data_bits = fd_frame_bits(frame_id, data)
        return nominal / channel.bitrate + data_bits / channel.effective_data_bitrate
    return classic_frame_bits(frame_id, data) / channel.bitrate


# Per-channel load ------------------------------------------------------------------------
@dataclass(frozen=True)
class ChannelLoad:
    channel: str
    bitrate: int  # [bit/s]
    fd: bool
    data_bitrate: int  # [bit/s]
    frames_per_second: float  # worst case
    worst_case_load: float  # fraction of the bus time (1.0 = 100 %)
    typical_load: float


def channel_messages(database: Database, channel: ChannelSpec, carries_gripper: bool = True) -> list[Message]:
    """The frames on this channel: the common ones, its cylinders' set-points and feedback, and the
    gripper's frames if it carries the manipulator's cylinders."""
    cylinders = set(channel.cylinder_indices)
    messages = []
    for message in database.messages:
        if message.frame_id in (GRIPPER_COMMAND_ID, GRIPPER_FEEDBACK_ID):
            if carries_gripper:
                messages.append(message)
            continue
        for base in (SETPOINT_BASE_ID, FEEDBACK_BASE_ID):
            if base <= message.frame_id < base + 0x80:
                if message.frame_id - base in cylinders:
                    messages.append(message)
                break
        else:
            messages.append(message)
    return messages


def database_cylinder_names(database: Database) -> list[str]:
    """The cylinder names in index order, from the set-point frames' names."""
    setpoints = sorted(
        (m for m in database.messages if SETPOINT_BASE_ID <= m.frame_id < SETPOINT_BASE_ID + 0x80),
        key=lambda m: m.frame_id,
    )
    return [m.name.removeprefix("PC_Setpoint_") for m in setpoints]


def message_rate(message: Message, setpoint_rate: float, feedback_rate: float, worst_case: bool) -> float:
    """Frames per second of `message`: its cycle time (set-points and feedback at the given rates), or
    for an event frame its minimum interval (worst case) or zero (typical)."""
    if SETPOINT_BASE_ID <= message.frame_id < SETPOINT_BASE_ID + 0x80:
        return setpoint_rate
    if FEEDBACK_BASE_ID <= message.frame_id < FEEDBACK_BASE_ID + 0x80:
        return feedback_rate
    attributes = message.dbc.attributes if message.dbc is not None else {}
    send_type = attributes["GenMsgSendType"].value if "GenMsgSendType" in attributes else 0
    if send_type in (1, "Event"):
        interval_ms = attributes["GenMsgDelayTime"].value if "GenMsgDelayTime" in attributes else 0
        if interval_ms <= 0:
            raise HydraulicsConfigError(f"event frame {message.name} has no minimum interval (GenMsgDelayTime)")
        return 1000.0 / interval_ms if worst_case else 0.0
    if not message.cycle_time:
        raise HydraulicsConfigError(f"cyclic frame {message.name} has no cycle time (GenMsgCycleTime)")
    return 1000.0 / message.cycle_time


PayloadSource = Callable[[Message, int], bytes]  # (message, counter) -> payload


def compute_channel_load(
    database: Database,
    channel: ChannelSpec,
    setpoint_rate: float,
    feedback_rate: float,
    typical_payload: PayloadSource | None = None,
    carries_gripper: bool = True,
) -> ChannelLoad:
    """Worst-case and typical load of one channel. Without `typical_payload`, typical uses zero payloads."""
    worst, typical, frames = 0.0, 0.0, 0.0
    for message in channel_messages(database, channel, carries_gripper):
        length = fd_payload_length(message.length) if channel.fd else message.length
        worst_rate = message_rate(message, setpoint_rate, feedback_rate, worst_case=True)
        frames += worst_rate
        worst += worst_rate * frame_time(length, channel)
        typical_rate = message_rate(message, setpoint_rate, feedback_rate, worst_case=False)
        if typical_rate > 0.0:
            times = [
                exact_frame_time(
                    message.frame_id,
                    typical_payload(message, k) if typical_payload else bytes(message.length),
                    channel,
                )
                for k in range(COUNTER_MODULO)
            ]
            typical += typical_rate * sum(times) / len(times)
    return ChannelLoad(
        channel.name, channel.bitrate, channel.fd, channel.effective_data_bitrate, frames, worst, typical
    )


def compute_bus_load(
    database: Database,
    layout: BusLayout,
    setpoint_rate: float,
    feedback_rate: float,
    typical_payload: PayloadSource | None = None,
) -> list[ChannelLoad]:
    """The load of every channel of `layout` (the gripper's frames on the manipulator's channel only)."""
    gripper = gripper_channel(layout, database_cylinder_names(database))
    return [
        compute_channel_load(database, channel, setpoint_rate, feedback_rate, typical_payload, k == gripper)
        for k, channel in enumerate(layout.channels)
    ]


def format_bus_load_table(loads: Sequence[ChannelLoad], limit: float | None = None) -> str:
    """A text table of the channels' loads (percent)."""
    rows = [f"{'channel':<12} {'bitrate':>9} {'fd':>3} {'data':>9} {'frames/s':>9} {'worst %':>8} {'typical %':>9}"]
    for load in loads:
        flag = "  > limit" if limit is not None and load.worst_case_load > limit else ""
        rows.append(
            f"{load.channel:<12} {load.bitrate:>9} {('yes' if load.fd else 'no'):>3} {load.data_bitrate:>9} "
            f"{load.frames_per_second:>9.0f} {100 * load.worst_case_load:>8.1f} {100 * load.typical_load:>9.1f}{flag}"
        )
    return "\n".join(rows)


def loads_by_channel(loads: Sequence[ChannelLoad]) -> Mapping[str, ChannelLoad]:
    return {load.channel: load for load in loads}
