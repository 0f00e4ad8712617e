"""The bus behind one small interface: python-can channels with reopen and logging.

This is the only module of the driver that imports python-can. Each channel has a
`can.Notifier` whose thread puts received frames into one thread-safe queue that the
executor drains without blocking; send errors and receive-thread errors mark the channel
failed, and `poll` reopens it with exponential back-off. With `log_file` every frame
sent and received (all channels) goes to a python-can writer (.blf, .asc, .log, ...).
"""

from __future__ import annotations

import contextlib
import math
import queue
import threading
import time
from collections.abc import Callable, Sequence
from typing import NamedTuple

import can

from curtainbot_hydraulics.exceptions import BusError

ERROR_PAUSE = 0.01  # [s] the receive thread pauses this long after a bus error (no busy loop)


class ReceivedFrame(NamedTuple):
    channel: int
    frame_id: int
    data: bytes
    timestamp: float  # [s] python-can's receive timestamp
    is_error_frame: bool = False


class _OutgoingMessage(can.Message):
    """A frame we send. python-can's virtual bus hands every other bus on the channel a
    `deepcopy` of it; can.Message's own deepcopy goes through the generic copy machinery and
    the constructor's checks (tens of us per copy, twice per frame). This one copies the
    already validated fields directly and gives each receiver its own plain can.Message
    with its own data: the same copy, a few us."""

    __slots__ = ()

    def __deepcopy__(self, memo) -> can.Message:
        copy = can.Message.__new__(can.Message)
        copy.timestamp = self.timestamp
        copy.arbitration_id = self.arbitration_id
        copy.is_extended_id = self.is_extended_id
        copy.is_remote_frame = self.is_remote_frame
        copy.is_error_frame = self.is_error_frame
        copy.channel = self.channel  # a str, an int or None: immutable
        copy.dlc = self.dlc
        copy.data = bytearray(self.data)
        copy.is_fd = self.is_fd
        copy.is_rx = self.is_rx
        copy.bitrate_switch = self.bitrate_switch
        copy.error_state_indicator = self.error_state_indicator
        return copy


class _QueueListener(can.Listener):
    def __init__(self, channel: int, frames: queue.SimpleQueue, owner: CanChannel) -> None:
        self.channel = channel
        self.frames = frames
        self.owner = owner

    def on_message_received(self, msg: can.Message) -> None:
        self.frames.put(
            ReceivedFrame(self.channel, msg.arbitration_id, bytes(msg.data), msg.timestamp, msg.is_error_frame)
        )

    def on_error(self, exc: Exception) -> None:
        self.owner.mark_failed(f"receive thread: {type(exc).__name__}: {exc}")
        time.sleep(ERROR_PAUSE)


def _start_measurement(writer: can.Listener, now: float) -> None:
    """Start the log's time base at the whole second before now [s, epoch]. python-can's ASC and
    BLF writers take it from the first frame logged; the channels' threads log out of order by a
    few ms, and a frame older than that start is written as an absolute time in ASC (read back as
    twice the epoch) and cannot be written in BLF. A whole second, because python-can 4.6.1 writes
    the ASC header's milliseconds without their leading zeros (.056 as .56: read back 0.5 s late)."""
    start = float(math.floor(now))
    if isinstance(writer, can.ASCWriter):
        writer.log_event("CAN log opened", timestamp=start)
    elif isinstance(writer, can.BLFWriter) and writer.start_timestamp is None:
        writer.start_timestamp = start


class _LockedWriter(can.Listener):
    """One log writer shared by every channel's thread and the sender. A channel's notifier
    stops its listeners when the channel closes (a reopen after a bus error, or shutdown):
    that `stop` is ignored, and the bus set closes the file once, with `close`."""

    def __init__(self, writer: can.Listener) -> None:
        self.writer = writer
        self.lock = threading.Lock()
        self.closed = False
        _start_measurement(writer, time.time())

    def on_message_received(self, msg: can.Message) -> None:
        with self.lock:
            if not self.closed:
                self.writer.on_message_received(msg)

    def stop(self) -> None:
        """A notifier's stop: the log stays open for the other channels."""

    def close(self) -> None:
        with self.lock:
            if not self.closed:
                self.closed = True
                self.writer.stop()


class CanChannel:
    """One python-can bus with its notifier, opened and reopened on demand."""

    def __init__(
        self,
        index: int,
        interface: str,
        channel: str,
        bitrate: int,
        fd: bool,
        data_bitrate: int,
        frames: queue.SimpleQueue,
        writer: _LockedWriter | None,
        backoff_initial: float,
        backoff_max: float,
        bus_factory: Callable[..., can.BusABC] = can.Bus,
        threaded: bool = True,
    ) -> None:
        self.index = index
        self.threaded = threaded
        self.interface = interface
        self.channel = channel
        self.bitrate = bitrate
        self.fd = fd
        self.data_bitrate = data_bitrate
        self.frames = frames
        self.writer = writer
        self.backoff_initial = backoff_initial
        self.backoff_max = backoff_max
        self.bus_factory = bus_factory
        self.bus: can.BusABC | None = None
        self.notifier: can.Notifier | None = None
        self.failure: str | None = None
        self.backoff = backoff_initial
        self.retry_at = 0.0
        self._lock = threading.Lock()

    def open(self) -> None:
        """Open the bus and start the notifier; raise BusError on failure."""
        kwargs = {"interface": self.interface, "channel": self.channel, "bitrate": self.bitrate, "fd": self.fd}
        if self.fd and self.data_bitrate:
            kwargs["data_bitrate"] = self.data_bitrate
        try:
            self.bus = self.bus_factory(**kwargs)
            if self.threaded:
                listeners: list[can.Listener] = [_QueueListener(self.index, self.frames, self)]
                if self.writer is not None:
                    listeners.append(self.writer)
                self.notifier = can.Notifier(self.bus, listeners, timeout=0.05)
        except (can.CanError, OSError, ValueError) as error:
            self.close()
            raise BusError(f"cannot open {self.interface}:{self.channel}: {error}", self.channel) from error
        with self._lock:
            self.failure = None
        self.backoff = self.backoff_initial

    def close(self) -> None:
        if self.notifier is not None:
            notifier, self.notifier = self.notifier, None
            with contextlib.suppress(Exception):
                notifier.stop(timeout=1.0)
        if self.bus is not None:
            bus, self.bus = self.bus, None
            with contextlib.suppress(Exception):
                bus.shutdown()

    def mark_failed(self, reason: str) -> None:
        with self._lock:
            if self.failure is None:
                self.failure = reason

    def take_failure(self) -> str | None:
        """The failure reason, if the channel failed since the last call that returned it."""
        with self._lock:
            return self.failure

    def send(self, frame_id: int, data: bytes) -> None:
        if self.bus is None or self.failure is not None:
            raise BusError(f"{self.channel} is down ({self.failure or 'not open'})", self.channel)
        message = _OutgoingMessage(
            arbitration_id=frame_id, data=data, is_extended_id=False, is_fd=self.fd, bitrate_switch=self.fd
        )
        try:
            self.bus.send(message, timeout=0.0)
        except (can.CanError, OSError, ValueError) as error:
            self.mark_failed(f"send failed: {error}")
            raise BusError(f"send on {self.channel} failed: {error}", self.channel) from error
        if self.writer is not None:
            message.timestamp = time.time()
            message.channel = self.channel
            message.is_rx = False
            self.writer.on_message_received(message)

    def poll(self, out: list[ReceivedFrame], limit: int) -> None:
        """Unthreaded channels: append what the bus holds (recv with timeout 0, never blocks)."""
        bus = self.bus
        if bus is None or self.failure is not None:
            return
        index, writer = self.index, self.writer
        try:
            for _ in range(limit):
                msg = bus.recv(0.0)
                if msg is None:
                    return
                out.append(ReceivedFrame(index, msg.arbitration_id, bytes(msg.data), msg.timestamp, msg.is_error_frame))
                if writer is not None:
                    writer.on_message_received(msg)
        except (can.CanError, OSError, ValueError) as error:
            self.mark_failed(f"receive: {type(error).__name__}: {error}")

    @property
    def is_open(self) -> bool:
        return self.bus is not None and self.failure is None


class CanBusSet:
    """All channels of the layout, one receive queue."""

    def __init__(
        self,
        interface: str,
        channels: Sequence[str],
        bitrate: int,
        fd: bool,
        data_bitrate: int,
        backoff_initial: float,
        backoff_max: float,
        log_file: str = "",
        bus_factory: Callable[..., can.BusABC] = can.Bus,
        threaded: bool = True,
    ) -> None:
        """threaded: a can.Notifier thread per channel (the driver); False: `drain` polls the
        buses (a simulated machine on the virtual bus: no receive threads to contend for the GIL)."""
        self.threaded = threaded
        self.frames: queue.SimpleQueue[ReceivedFrame] = queue.SimpleQueue()
        self.writer: _LockedWriter | None = None
        if log_file:
            try:
                self.writer = _LockedWriter(can.Logger(log_file))
            except (OSError, ValueError) as error:
                raise BusError(f"cannot open the CAN log {log_file}: {error}") from error
        self.channels = [
            CanChannel(
                k,
                interface,
                name,
                bitrate,
                fd,
                data_bitrate,
                self.frames,
                self.writer,
                backoff_initial,
                backoff_max,
                bus_factory,
                threaded,
            )
            for k, name in enumerate(channels)
        ]

    def open(self, now: float) -> list[tuple[int, str]]:
        """Open every channel; return (channel, error) for the ones that failed (retried by poll)."""
        failures = []
        for channel in self.channels:
            try:
                channel.open()
            except BusError as error:
                channel.failure = str(error)
                channel.retry_at = now + channel.backoff
                failures.append((channel.index, str(error)))
        return failures

    def send(self, channel: int, frame_id: int, data: bytes) -> None:
        self.channels[channel].send(frame_id, data)

    def drain(self, limit: int = 10_000) -> list[ReceivedFrame]:
        """Every frame received so far (never blocks)."""
        frames: list[ReceivedFrame] = []
        if not self.threaded:
            for channel in self.channels:
                channel.poll(frames, limit - len(frames))
            return frames
        get = self.frames.get_nowait
        for _ in range(limit):
            try:
                frames.append(get())
            except queue.Empty:
                break
        return frames

    def poll(self, now: float) -> tuple[list[tuple[int, str]], list[int]]:
        """Check the channels: returns (newly failed (channel, reason), reopened channels).

        A failed channel is closed and reopened after its back-off, which doubles on every
        failed attempt up to backoff_max and resets once the bus is open again.
        """
        failed, reopened = [], []
        for channel in self.channels:
            reason = channel.take_failure()
            if reason is not None and channel.bus is not None:
                channel.close()
                channel.retry_at = now + channel.backoff
                failed.append((channel.index, reason))
            elif channel.bus is None and now >= channel.retry_at:
                try:
                    channel.open()
                    reopened.append(channel.index)
                except BusError as error:
                    channel.failure = str(error)
                    channel.backoff = min(channel.backoff * 2.0, channel.backoff_max)
                    channel.retry_at = now + channel.backoff
        return failed, reopened

    def close(self) -> None:
        for channel in self.channels:
            channel.close()
        if self.writer is not None:
            self.writer.close()
            self.writer = None
