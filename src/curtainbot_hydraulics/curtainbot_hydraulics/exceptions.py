"""Exceptions of the hydraulics driver: one root, subclasses that carry what failed.

Third-party errors (python-can's ``can.CanError``, cantools' encode/decode errors) are
caught at the boundary and re-raised as one of these, so that the node catches one type.
"""

from __future__ import annotations


class HydraulicsError(Exception):
    """Root of every error raised by curtainbot_hydraulics."""


class HydraulicsConfigError(HydraulicsError):
    """A driver parameter, the bus layout or the CAN database is invalid (names the key)."""


class CodecError(HydraulicsError):
    """A frame could not be encoded or decoded."""

    def __init__(self, message: str, frame: str = "", signal: str = "") -> None:
        super().__init__(message)
        self.frame = frame
        self.signal = signal


class SignalRangeError(CodecError):
    """A signal value lies outside the range the database gives for it (or is not finite)."""

    def __init__(self, frame: str, signal: str, value: float, minimum: float, maximum: float) -> None:
        super().__init__(f"{frame}.{signal} = {value!r} is outside [{minimum}, {maximum}]", frame=frame, signal=signal)
        self.value = value
        self.minimum = minimum
        self.maximum = maximum


class ChecksumError(CodecError):
    """A received frame's checksum does not match its content."""

    def __init__(self, frame: str, received: int, expected: int) -> None:
        super().__init__(f"{frame}: checksum 0x{received:02x}, expected 0x{expected:02x}", frame=frame)
        self.received = received
        self.expected = expected


class UnknownFrameError(CodecError):
    """A frame ID that the database does not define."""

    def __init__(self, frame_id: int) -> None:
        super().__init__(f"unknown frame ID 0x{frame_id:03x}")
        self.frame_id = frame_id


class CommandRejectedError(HydraulicsError):
    """A joint command was rejected (wrong size, unknown names, non-finite values)."""


class StaleCommandError(CommandRejectedError):
    """A joint command whose stamp is too old or too far ahead on the driver's clock."""


class AllocationError(HydraulicsError):
    """A module's torque cannot be distributed (no cylinder has a moment arm)."""


class BusError(HydraulicsError):
    """The CAN bus failed: open, send or receive (wraps ``can.CanError``)."""

    def __init__(self, message: str, channel: str = "") -> None:
        super().__init__(message)
        self.channel = channel
