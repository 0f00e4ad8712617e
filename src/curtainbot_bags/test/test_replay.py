"""replay_bag over real DDS: a subscriber receives the recorded bytes unchanged, at the
recorded spacing divided by the rate, only for the selected topics, /clock only when asked;
and the timeline core on a fake clock."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from ament_index_python.packages import get_package_prefix
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from ros_helpers import filled_message
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String

from curtainbot_bags.bag_reader import RawMessage
from curtainbot_bags.bag_writer import BagWriter
from curtainbot_bags.replay import ReplayOptions, play, schedule
from curtainbot_msgs.msg import WbcStatus

START = 1_700_000_000 * 10**9


def _bag(path: Path) -> dict[str, list[tuple[int, bytes]]]:
    """1.2 s: /status every 40 ms, /text every 100 ms (offset by 7 ms), /excluded, /clock."""
    written: dict[str, list[tuple[int, bytes]]] = {"/status": [], "/text": [], "/excluded": [], "/clock": []}
    for k in range(30):
        written["/status"].append((START + k * 40_000_000, serialize_message(filled_message(WbcStatus, k + 1))))
        written["/clock"].append((START + k * 40_000_000 + 1, serialize_message(Clock())))
    for k in range(12):
        written["/text"].append((START + 7_000_000 + k * 100_000_000, serialize_message(String(data=f"t{k}"))))
        written["/excluded"].append((START + 8_000_000 + k * 100_000_000, serialize_message(String(data="x"))))
    types = {
        "/status": "curtainbot_msgs/msg/WbcStatus",
        "/text": "std_msgs/msg/String",
        "/excluded": "std_msgs/msg/String",
        "/clock": "rosgraph_msgs/msg/Clock",
    }
    everything = sorted((t, topic, data) for topic, items in written.items() for t, data in items)
    with BagWriter(path) as writer:
        for log_time, topic, data in everything:
            writer.write(topic, types[topic], log_time, data)
    return written


def _aligned(data: bytes) -> bytes:
    return data + bytes(-len(data) % 4)


@pytest.mark.ros
@pytest.mark.timeout(60)
def test_subscribers_get_the_recorded_bytes_at_the_recorded_spacing(ros_context, tmp_path) -> None:
    import rclpy

    written = _bag(tmp_path / "bag")
    node = rclpy.create_node("replay_listener", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    received: dict[str, list[tuple[float, bytes]]] = {topic: [] for topic in written}
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    classes = {"/status": WbcStatus, "/text": String, "/excluded": String, "/clock": Clock}
    for topic, cls in classes.items():
        node.create_subscription(
            cls, topic, lambda data, t=topic: received[t].append((time.perf_counter(), data)), qos, raw=True
        )
    executable = Path(get_package_prefix("curtainbot_bags")) / "lib" / "curtainbot_bags" / "replay_bag"
    rate = 2.0
    replay = subprocess.Popen(
        [
            str(executable),
            str(tmp_path / "bag"),
            "--rate",
            str(rate),
            "--exclude",
            "/excl*",
            "--delay",
            "0.5",
            "--wait-for-subscribers",
            "15",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        deadline = time.monotonic() + 30.0
        while replay.poll() is None and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.002)
        for _ in range(50):  # what is still in flight
            executor.spin_once(timeout_sec=0.01)
    finally:
        if replay.poll() is None:
            replay.kill()
        log = replay.communicate(timeout=10)[0]
        node.destroy_node()
    assert replay.returncode == 0, log
    assert received["/excluded"] == [] and received["/clock"] == []  # excluded; /clock only with --clock
    arrivals = []
    for topic in ("/status", "/text"):
        # The recorded bytes, up to the zeros DDS adds to reach a 4-byte boundary (RTPS
        # aligns every submessage; a String of 11 bytes arrives as 12).
        assert [data for _, data in received[topic]] == [_aligned(data) for _, data in written[topic]], topic
        arrivals += [(t, log_time) for (t, _), (log_time, _) in zip(received[topic], written[topic], strict=True)]
    arrivals.sort()
    arrival = np.array([a for a, _ in arrivals])
    due = np.array([(log_time - START) * 1e-9 / rate for _, log_time in arrivals])
    # The schedule itself is tested on a fake clock (below); the bytes above came in each topic's
    # recorded order; here the rate, with room for a loaded machine's delays (a receiver stalled
    # for 0.1-0.3 s): the replay neither rushes nor runs at rate 1 (twice as long).
    span, due_span = arrival[-1] - arrival[0], due[-1] - due[0]
    assert 0.5 * due_span < span < 1.75 * due_span, (span, due_span)


def test_timeline_on_a_fake_clock() -> None:
    messages = [RawMessage("/a", "std_msgs/msg/String", START + k * 10**8, b"a") for k in range(10)]
    messages.insert(3, RawMessage("/clock", "rosgraph_msgs/msg/Clock", START + 2 * 10**8 + 5, b"c"))
    options = ReplayOptions(rate=4.0, clock=True, start=0.2, duration=0.5)
    timeline = list(schedule(messages, options, START))
    assert [m.topic for _, m in timeline] == ["/a", "/clock", "/a", "/a", "/a", "/a"]
    expected = pytest.approx([0.0, 1.25e-9, 0.025, 0.05, 0.075, 0.1], abs=1e-12)
    assert [due for due, _ in timeline] == expected
    now = [10.0]
    published = []

    def sleep(seconds: float) -> None:
        now[0] += seconds

    stats = play(timeline, lambda m: published.append((now[0], m.topic)), clock=lambda: now[0], sleep=sleep)
    assert [t - 10.0 for t, _ in published] == expected
    assert stats.published == {"/a": 5, "/clock": 1} and stats.late == pytest.approx(0.0, abs=1e-12)
    assert not ReplayOptions(topics=("/joint_*",)).plays("/base_state")
    assert ReplayOptions(topics=("/joint_*",)).plays("/joint_states")
    assert not ReplayOptions().plays("/clock")


def test_replay_bag_refuses_a_missing_bag(tmp_path) -> None:
    result = subprocess.run(
        [sys.executable, "-m", "curtainbot_bags.replay_node", str(tmp_path / "nothing")],
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert result.returncode == 1 and "nothing" in result.stderr
