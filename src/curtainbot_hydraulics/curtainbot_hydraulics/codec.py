"""Encode and decode the protocol's frames over the CAN database, with range checks.

cantools reads the database; the bit packing is precompiled from it per frame (a few
microseconds per frame instead of cantools' tens, and tests check it against cantools'
own encode/decode). On top, what the protocol needs and cantools does not do:
every value is checked against the database's range (NaN and infinities are rejected,
enumerations must name a defined value), the rolling counter is set by the caller and
the checksum by the codec, and received frames are checked for length and checksum.
Database errors are re-raised as HydraulicsConfigError, codec errors as CodecError.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import cantools
import numpy as np
from cantools.database.can import Database, Message

from curtainbot_hydraulics.exceptions import (
    ChecksumError,
    CodecError,
    HydraulicsConfigError,
    SignalRangeError,
    UnknownFrameError,
)
from curtainbot_hydraulics.protocol import COUNTER_MODULO

PROTOCOL_SIGNALS = ("counter", "checksum")


def _crc8_table() -> tuple[int, ...]:
    table = []
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
        table.append(crc)
    return tuple(table)


_CRC8_TABLE = _crc8_table()
_CRC8_ARRAY = np.array(_CRC8_TABLE, dtype=np.uint8)


def crc8_sae_j1850(data: bytes | bytearray) -> int:
    """CRC-8 SAE J1850: polynomial 0x1D, initial value 0xFF, final XOR 0xFF."""
    crc = 0xFF
    for byte in data:
        crc = _CRC8_TABLE[crc ^ byte]
    return crc ^ 0xFF


def frame_checksum(frame_id: int, data: bytes | bytearray) -> int:
    """The protocol's checksum of a frame: CRC-8 over the ID (2 bytes, LSB first) and data[:-1]."""
    return crc8_sae_j1850(bytes((frame_id & 0xFF, (frame_id >> 8) & 0xFF)) + bytes(data[:-1]))


@dataclass(frozen=True)
class _Field:
    """One signal's bit field (little-endian) and scaling, precomputed from the database."""

    name: str
    start: int
    mask: int
    signed: bool
    scale: float
    offset: float
    raw_min: int
    raw_max: int
    minimum: float  # physical range from the database
    maximum: float
    tolerance: float
    choices: frozenset[int] | None  # the defined values of an enumeration


def _layout(message: Message) -> list[_Field]:
    fields = []
    for s in message.signals:
        if s.byte_order != "little_endian" or s.is_float or s.is_multiplexer or s.multiplexer_ids:
            raise HydraulicsConfigError(f"{message.name}.{s.name}: only little-endian integer signals are supported")
        raw_min = -(1 << (s.length - 1)) if s.is_signed else 0
        raw_max = (1 << (s.length - 1)) - 1 if s.is_signed else (1 << s.length) - 1
        choices = frozenset(int(k) for k in s.choices) if s.choices else None
        fields.append(
            _Field(
                s.name,
                s.start,
                (1 << s.length) - 1,
                s.is_signed,
                float(s.scale),
                float(s.offset),
                raw_min,
                raw_max,
                float(s.minimum),
                float(s.maximum),
                1e-9 * max(1.0, abs(float(s.scale))),
                choices,
            )
        )
    return fields


@dataclass(frozen=True)
class DecodedFrame:
    """A received frame: its database name, ID, physical signal values and counter."""

    name: str
    frame_id: int
    signals: dict[str, float]
    counter: int


class Codec:
    """Encoder/decoder of the protocol's frames (one database, any number of channels)."""

    def __init__(self, database: Database) -> None:
        self.database = database
        self._by_name: dict[str, Message] = {m.name: m for m in database.messages}
        self._by_id: dict[int, Message] = {m.frame_id: m for m in database.messages}
        self._signal_names: dict[str, set[str]] = {}
        self._layouts: dict[str, list[_Field]] = {}
        for message in database.messages:
            names = {s.name for s in message.signals}
            missing = [s for s in PROTOCOL_SIGNALS if s not in names]
            if missing:
                raise HydraulicsConfigError(f"{message.name}: lacks the protocol signals {missing}")
            checksum = message.get_signal_by_name("checksum")
            if checksum.start != 8 * (message.length - 1) or checksum.length != 8:
                raise HydraulicsConfigError(f"{message.name}: checksum must be the last byte")
            self._signal_names[message.name] = {s.name for s in message.signals} - set(PROTOCOL_SIGNALS)
            self._layouts[message.name] = _layout(message)

    @classmethod
    def from_file(cls, path: str | Path) -> Codec:
        try:
            database = cantools.database.load_file(str(path))
        except (OSError, cantools.database.UnsupportedDatabaseFormatError) as error:
            raise HydraulicsConfigError(f"cannot read the CAN database {path}: {error}") from error
        return cls(database)

    def message(self, name: str) -> Message:
        try:
            return self._by_name[name]
        except KeyError:
            raise CodecError(f"no frame {name!r} in the database", frame=name) from None

    def frame_id(self, name: str) -> int:
        return self.message(name).frame_id

    def signal_range(self, frame: str, signal: str) -> tuple[float, float]:
        """[minimum, maximum] of a signal in physical units."""
        s = self.message(frame).get_signal_by_name(signal)
        return float(s.minimum), float(s.maximum)

    def check(self, name: str, values: Mapping[str, float]) -> None:
        """Raise SignalRangeError (or CodecError) unless `values` is a valid, complete payload."""
        self._pack(name, values, 0)

    def encode(self, name: str, values: Mapping[str, float], counter: int) -> bytes:
        """The payload of frame `name`: physical `values` (every non-protocol signal), the counter and checksum."""
        message = self._by_name.get(name)
        if message is None:
            raise CodecError(f"no frame {name!r} in the database", frame=name)
        data = bytearray(self._pack(name, values, counter).to_bytes(message.length, "little"))
        data[-1] = frame_checksum(message.frame_id, data)
        return bytes(data)

    def _pack(self, name: str, values: Mapping[str, float], counter: int) -> int:
        """Range-check `values` and pack them with the counter into the frame's bits (checksum 0)."""
        fields = self._layouts.get(name)
        if fields is None:
            raise CodecError(f"no frame {name!r} in the database", frame=name)
        if values.keys() != self._signal_names[name]:
            raise CodecError(
                f"{name}: signals {sorted(values)} given, expected {sorted(self._signal_names[name])}", frame=name
            )
        word = 0
        for f in fields:
            if f.name == "counter":
                raw = counter % COUNTER_MODULO
            elif f.name == "checksum":
                continue
            else:
                value = values[f.name]
                try:
                    value = float(value)
                except (TypeError, ValueError):
                    raise CodecError(f"{name}.{f.name}: {value!r} is not a number", frame=name, signal=f.name) from None
                if not (f.minimum - f.tolerance <= value <= f.maximum + f.tolerance):  # False for NaN
                    raise SignalRangeError(name, f.name, value, f.minimum, f.maximum)
                if f.choices is not None and value not in f.choices:
                    raise SignalRangeError(name, f.name, value, min(f.choices), max(f.choices))
                raw = round((value - f.offset) / f.scale)
                raw = min(max(raw, f.raw_min), f.raw_max)
            word |= (raw & f.mask) << f.start
        return word

    def decode(self, frame_id: int, data: bytes | bytearray) -> DecodedFrame:
        """Decode a received frame; raise UnknownFrameError, CodecError (length) or ChecksumError."""
        message = self._by_id.get(frame_id)
        if message is None:
            raise UnknownFrameError(frame_id)
        if len(data) != message.length:
            raise CodecError(f"{message.name}: {len(data)} bytes, expected {message.length}", frame=message.name)
        expected = frame_checksum(frame_id, data)
        if data[-1] != expected:
            raise ChecksumError(message.name, data[-1], expected)
        word = int.from_bytes(data, "little")
        signals: dict[str, float] = {}
        counter = 0
        for f in self._layouts[message.name]:
            raw = (word >> f.start) & f.mask
            if f.signed and raw > f.raw_max:
                raw -= f.mask + 1
            if f.name == "counter":
                counter = raw
            elif f.name != "checksum":
                signals[f.name] = raw * f.scale + f.offset
        return DecodedFrame(message.name, frame_id, signals, counter)


class BatchCodec:
    """Encode or decode many frames of one signal layout in one numpy pass.

    For frame families that share their layout and differ only in ID (the 30
    `PC_Setpoint_*`, the 30 `MC_Feedback_*`): the same range checks, rounding, packing,
    counter and CRC-8 as `Codec.encode` / `Codec.decode`, byte for byte (a test checks
    it), at a few microseconds for the whole family instead of per frame.
    `index` arguments select frames by their position in `names`.
    """

    def __init__(self, codec: Codec, names: list[str] | tuple[str, ...]) -> None:
        if not names:
            raise HydraulicsConfigError("BatchCodec needs at least one frame")
        messages = [codec.message(name) for name in names]
        self.names = tuple(names)
        self.length = messages[0].length
        fields = codec._layouts[self.names[0]]
        shape = [(f.start, f.mask, f.signed, f.scale, f.offset, f.minimum, f.maximum, f.choices) for f in fields]
        for name, message in zip(self.names, messages, strict=True):
            other = codec._layouts[name]
            if (
                message.length != self.length
                or [(f.start, f.mask, f.signed, f.scale, f.offset, f.minimum, f.maximum, f.choices) for f in other]
                != shape
                or [f.name for f in other] != [f.name for f in fields]
            ):
                raise HydraulicsConfigError(f"{name}: not the layout of {self.names[0]}")
        if self.length > 8:
            raise HydraulicsConfigError(f"{self.names[0]}: batch coding supports frames of up to 8 bytes")
        self.fields = fields
        self.signal_names = codec._signal_names[self.names[0]]
        self.frame_ids = np.array([m.frame_id for m in messages], dtype=np.int64)
        self._all = np.arange(len(names))
        # The value signals as columns: one numpy pass over (frames x signals) for all of them.
        self._columns = [f for f in fields if f.name not in PROTOCOL_SIGNALS]
        self._column_names = [f.name for f in self._columns]
        cols = self._columns
        self._low = np.array([f.minimum - f.tolerance for f in cols])
        self._high = np.array([f.maximum + f.tolerance for f in cols])
        self._offset = np.array([f.offset for f in cols])
        self._scale = np.array([f.scale for f in cols])
        self._raw_min = np.array([f.raw_min for f in cols], dtype=float)
        self._raw_max = np.array([f.raw_max for f in cols], dtype=float)
        self._mask = np.array([f.mask for f in cols], dtype=np.int64)
        self._start = np.array([f.start for f in cols], dtype=np.uint64)
        self._enumerations = [(j, np.array(sorted(f.choices), dtype=float)) for j, f in enumerate(cols) if f.choices]
        counter = next(f for f in fields if f.name == "counter")
        self._counter_start, self._counter_mask = np.uint64(counter.start), np.uint64(counter.mask)
        # All fields (for decoding), counter included.
        decoded = [f for f in fields if f.name != "checksum"]
        self._d_names = [f.name for f in decoded]
        self._d_start = np.array([f.start for f in decoded], dtype=np.uint64)
        self._d_mask = np.array([f.mask for f in decoded], dtype=np.uint64)
        self._d_signed = np.array([f.signed for f in decoded])
        self._d_raw_max = np.array([f.raw_max for f in decoded], dtype=np.int64)
        self._d_wrap = np.array([f.mask + 1 for f in decoded], dtype=np.int64)
        self._d_scale = np.array([f.scale for f in decoded])
        self._d_offset = np.array([f.offset for f in decoded])
        self._d_counter = self._d_names.index("counter")
        # CRC-8 is affine in the message bytes: crc = c(ID) ^ XOR_j P[j, byte_j] for the payload
        # bytes before the checksum, with c(ID) the contribution of the initial value and the ID.
        size = self.length - 1
        self._crc_position = np.array(
            [[_crc_run(0, bytes([b]) + bytes(size - 1 - j)) for b in range(256)] for j in range(size)],
            dtype=np.uint8,
        )
        self._crc_rows = np.arange(size)
        self._id_crc = np.array(
            [_crc_run(0xFF, bytes((i & 0xFF, (i >> 8) & 0xFF)) + bytes(size)) ^ 0xFF for i in self.frame_ids.tolist()],
            dtype=np.uint8,
        )

    def _checksums(self, data: np.ndarray, index: np.ndarray) -> np.ndarray:
        """The checksum byte of each row of `data` (frames x length), as `frame_checksum`."""
        if self.length == 1:
            return self._id_crc[index]
        parts = self._crc_position[self._crc_rows, data[:, : self.length - 1]]
        return np.bitwise_xor.reduce(parts, axis=1) ^ self._id_crc[index]

    def encode(self, values: Mapping[str, np.ndarray | float], counters: np.ndarray, index=None) -> list[bytes]:
        """The payloads of frames `index` (default: all) with signal arrays `values` and `counters`."""
        index = self._all if index is None else np.asarray(index)
        n = len(index)
        if values.keys() != self.signal_names:
            raise CodecError(
                f"{self.names[0]}: signals {sorted(values)} given, expected {sorted(self.signal_names)}",
                frame=self.names[0],
            )
        try:
            table = np.empty((n, len(self._columns)))
            for j, name in enumerate(self._column_names):
                table[:, j] = values[name]
        except (TypeError, ValueError):
            raise CodecError(f"{self.names[0]}: signal values are not numbers", frame=self.names[0]) from None
        ok = (table >= self._low) & (table <= self._high)  # False for NaN
        for j, choices in self._enumerations:
            ok[:, j] &= (table[:, j, None] == choices).any(axis=1)
        if not ok.all():
            # The first bad value in frame order, reported as Codec.encode does (range, then enumeration).
            row, j = (int(v[0]) for v in np.nonzero(~ok))
            f, value = self._columns[j], float(table[row, j])
            low, high = f.minimum, f.maximum
            if f.choices is not None and f.minimum - f.tolerance <= value <= f.maximum + f.tolerance:
                low, high = min(f.choices), max(f.choices)
            raise SignalRangeError(self.names[index[row]], f.name, value, low, high)
        raw = np.clip(np.rint((table - self._offset) / self._scale), self._raw_min, self._raw_max).astype(np.int64)
        fields = (raw & self._mask).astype(np.uint64) << self._start
        word = np.bitwise_or.reduce(fields, axis=1)
        word |= (np.asarray(counters, dtype=np.uint64) % np.uint64(COUNTER_MODULO) & self._counter_mask) << (
            self._counter_start
        )
        data = word.astype("<u8").view(np.uint8).reshape(n, 8)[:, : self.length].copy()
        data[:, -1] = self._checksums(data, index)
        buffer = data.tobytes()
        size = self.length
        return [buffer[k * size : (k + 1) * size] for k in range(n)]

    def decode(self, index, payloads: list[bytes]) -> tuple[np.ndarray, dict[str, np.ndarray], np.ndarray]:
        """(valid, signals, counters) of frames `index` with `payloads` of the family's length.

        `valid` is False where the checksum is wrong (those entries' values are garbage:
        decode them with `Codec.decode` for the error).
        """
        index = np.asarray(index)
        n = len(index)
        data = np.frombuffer(b"".join(payloads), dtype=np.uint8).reshape(n, self.length)
        valid = data[:, -1] == self._checksums(data, index)
        if self.length == 8:
            word = data.view("<u8").ravel()
        else:
            padded = np.zeros((n, 8), dtype=np.uint8)
            padded[:, : self.length] = data
            word = padded.view("<u8").ravel()
        raw = ((word[:, None] >> self._d_start) & self._d_mask).astype(np.int64)
        raw = np.where(self._d_signed & (raw > self._d_raw_max), raw - self._d_wrap, raw)
        physical = raw * self._d_scale + self._d_offset
        signals = {name: physical[:, j] for j, name in enumerate(self._d_names) if j != self._d_counter}
        return valid, signals, raw[:, self._d_counter]


def _crc_run(crc: int, data: bytes) -> int:
    """The CRC-8 register after `data` from `crc` (no final XOR)."""
    for byte in data:
        crc = _CRC8_TABLE[crc ^ byte]
    return crc
