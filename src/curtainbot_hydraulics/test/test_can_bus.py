"""The python-can adapter: receive queue, failure detection (send and receive thread), reopen with back-off."""

from __future__ import annotations

import itertools
import time

import can
import pytest

from curtainbot_hydraulics.can_bus import CanBusSet
from curtainbot_hydraulics.exceptions import BusError


def _wait(condition, timeout: float = 2.0) -> bool:
    deadline = time.monotonic() + timeout
    while not condition() and time.monotonic() < deadline:
        time.sleep(0.01)
    return condition()


@pytest.fixture
def buses(channel_names):
    made = []

    def make(**kwargs) -> CanBusSet:
        made.append(CanBusSet("virtual", channel_names[:1], 1_000_000, False, 0, 0.05, 0.4, **kwargs))
        return made[-1]

    yield make
    for b in made:
        b.close()


def test_frames_arrive_in_the_queue_and_go_out(buses, channel_names) -> None:
    bus_set = buses()
    assert bus_set.open(0.0) == []
    peer = can.Bus(interface="virtual", channel=channel_names[0])
    try:
        peer.send(can.Message(arbitration_id=0x123, data=b"\x01\x02", is_extended_id=False))
        assert _wait(lambda: not bus_set.frames.empty())
        (frame,) = bus_set.drain()
        assert (frame.channel, frame.frame_id, frame.data) == (0, 0x123, b"\x01\x02")
        bus_set.send(0, 0x100, b"\x00\x01\x02\x03")
        received = peer.recv(timeout=1.0)
        assert received.arbitration_id == 0x100 and bytes(received.data) == b"\x00\x01\x02\x03"
    finally:
        peer.shutdown()


def test_a_dead_receive_thread_is_detected_and_the_bus_reopened(buses) -> None:
    bus_set = buses()
    bus_set.open(0.0)
    channel = bus_set.channels[0]
    listener = channel.notifier.listeners[0]
    listener.on_error(can.CanOperationError("receive failed (injected)"))
    failed, reopened = bus_set.poll(1.0)
    assert failed == [(0, "receive thread: CanOperationError: receive failed (injected)")] and not reopened
    assert not channel.is_open
    with pytest.raises(BusError):
        bus_set.send(0, 0x100, b"\x00")
    assert bus_set.poll(1.01) == ([], [])  # back-off not over
    assert bus_set.poll(1.06) == ([], [0])
    assert channel.is_open


def test_reopen_backs_off_exponentially(buses) -> None:
    attempts = []

    def flaky_bus(**kwargs):
        attempts.append(kwargs)
        if len(attempts) <= 3:
            raise can.CanInitializationError("no such device (injected)")
        return can.Bus(**kwargs)

    bus_set = buses(bus_factory=flaky_bus)
    failures = bus_set.open(0.0)
    assert failures and "no such device" in failures[0][1]
    times = []
    t = 0.0
    while not bus_set.channels[0].is_open and t < 5.0:
        t = round(t + 0.01, 2)
        before = len(attempts)
        bus_set.poll(t)
        if len(attempts) > before:
            times.append(t)
    assert bus_set.channels[0].is_open
    gaps = [b - a for a, b in itertools.pairwise(times)]
    assert gaps == pytest.approx([0.1, 0.2], abs=0.011)  # 0.05 s first, doubled per failed attempt (max 0.4 s)
    assert times[0] == pytest.approx(0.05)


@pytest.mark.parametrize("suffix", [".asc", ".blf"])
@pytest.mark.parametrize("opened_at", [1797905055.056, 1797905055.004, 1797905055.999])
def test_the_log_gives_back_each_frames_time(buses, channel_names, tmp_path, monkeypatch, suffix, opened_at) -> None:
    """Times whose milliseconds have leading zeros, read back by python-can's own reader."""
    import curtainbot_hydraulics.can_bus as can_bus

    sent_at = iter(opened_at + 0.0005 * k for k in itertools.count(1))
    monkeypatch.setattr(can_bus, "time", type("Clock", (), {"time": staticmethod(lambda: next(sent_at))}))
    log = tmp_path / f"can{suffix}"
    bus_set = buses(log_file=str(log))  # opened at `opened_at`, then every frame sent 0.5 ms later
    bus_set.open(0.0)
    for k in range(3):
        bus_set.send(0, 0x100 + k, bytes([k]))
    bus_set.close()
    with can.LogReader(str(log), **({"relative_timestamp": False} if suffix == ".asc" else {})) as reader:
        times = {m.arbitration_id: m.timestamp for m in reader if not m.is_error_frame}
    expected = {0x100 + k: opened_at + 0.0005 * (k + 2) for k in range(3)}  # the writer's start took one tick
    assert times == pytest.approx(expected, abs=2e-5)  # BLF keeps 10 us
