"""The bag_recorder executable over real DDS: it records what a test publisher sends (ours
and standard types, one topic typed only by the graph), and SIGINT or SIGTERM leaves a
valid bag holding every message in order."""

from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_prefix
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from ros_helpers import filled_message, spin_until
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from curtainbot_bags.bag_reader import read_bag, read_index
from curtainbot_bags.recorder_node import BagRecorderNode
from curtainbot_msgs.msg import CylinderStates, WbcStatus

pytestmark = pytest.mark.ros

TOPICS = {  # topic -> (class, type given to the recorder; "" = from the graph)
    "/joint_states": (JointState, "sensor_msgs/msg/JointState"),
    "/cylinder_states": (CylinderStates, "curtainbot_msgs/msg/CylinderStates"),
    "/wbc_status": (WbcStatus, "curtainbot_msgs/msg/WbcStatus"),
    "/late_topic": (String, ""),
}
COUNT = 100  # per topic, at 100 Hz: one second


def _message(cls: type, k: int) -> object:
    if cls is JointState:  # no efforts: Fast DDS pads this message to 8 bytes (4 more than rosbags allows)
        return JointState(name=["a", "b"], position=[float(k), -1.0], velocity=[0.5, float(k)])
    if cls is String:
        return String(data=f"message {k}")
    message = filled_message(cls, seed=k + 1)
    message.header.stamp.sec, message.header.frame_id = k, "odom"
    return message


def _start_recorder(output: Path, *parameters: str) -> subprocess.Popen:
    executable = Path(get_package_prefix("curtainbot_bags")) / "lib" / "curtainbot_bags" / "bag_recorder"
    topics = ",".join(TOPICS)
    types = ",".join(f'"{t}"' for _, t in TOPICS.values())
    return subprocess.Popen(
        [
            str(executable),
            "--ros-args",
            "-p",
            f"output_dir:={output}",
            "-p",
            "bag_name:=run",
            "-p",
            f"topics:=[{topics}]",
            "-p",
            f"types:=[{types}]",
            "-p",
            "graph_poll_period:=0.2",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


@pytest.mark.timeout(60)
@pytest.mark.parametrize(
    ("stop_signal", "sim_time"),
    [(signal.SIGINT, False), (signal.SIGTERM, True)],  # sim time without /clock: log time is the system's
    ids=["SIGINT", "SIGTERM-use_sim_time"],
)
def test_records_every_message_in_order_and_closes_on_signal(ros_context, tmp_path, stop_signal, sim_time) -> None:
    recorder = _start_recorder(tmp_path, f"use_sim_time:={str(sim_time).lower()}")
    node = None
    try:
        import rclpy

        node = rclpy.create_node("bag_test_publisher", context=ros_context)
        executor = SingleThreadedExecutor(context=ros_context)
        executor.add_node(node)
        qos = QoSProfile(depth=COUNT, reliability=ReliabilityPolicy.RELIABLE)
        publishers = {topic: node.create_publisher(cls, topic, qos) for topic, (cls, _) in TOPICS.items()}
        matched = spin_until(executor, lambda: all(p.get_subscription_count() for p in publishers.values()), 20.0)
        assert matched, f"recorder did not subscribe: {recorder.poll()} {_output(recorder)}"
        sent = {topic: [] for topic in TOPICS}
        for k in range(COUNT):
            for topic, (cls, _) in TOPICS.items():
                message = _message(cls, k)
                publishers[topic].publish(message)
                sent[topic].append(message)
            executor.spin_once(timeout_sec=0.01)
        time.sleep(0.5)  # the last messages cross DDS
    finally:
        recorder.send_signal(stop_signal)
        code = recorder.wait(timeout=15)
        if node is not None:
            node.destroy_node()
    log = recorder.stdout.read()
    assert code == 0, log
    assert "closed" in log

    bag = read_bag(tmp_path / "run", keep_raw=True)
    assert bag.storage == "mcap" and not bag.undecodable
    assert bag.types == {
        "/joint_states": "sensor_msgs/msg/JointState",
        "/cylinder_states": "curtainbot_msgs/msg/CylinderStates",
        "/wbc_status": "curtainbot_msgs/msg/WbcStatus",
        "/late_topic": "std_msgs/msg/String",
    }
    for topic, (cls, _) in TOPICS.items():
        data = bag[topic]
        assert len(data) == COUNT, topic
        assert all(b >= a for a, b in zip(data.log_time_ns, data.log_time_ns[1:], strict=False))
        # The recorded bytes decode (rclpy, i.e. rmw_fastrtps) to exactly what was sent, in order.
        assert [deserialize_message(raw, cls) for raw in data.raw] == sent[topic], topic
    # rosbags' decoding of the same bytes agrees field by field.
    joints = bag["/joint_states"]
    assert joints.field("position")[:, 0].tolist() == [float(k) for k in range(COUNT)]
    status = bag["/wbc_status"]
    assert status.field("support_margin").tolist() == [m.support_margin for m in sent["/wbc_status"]]
    assert status.field("contact_forces.force.z").tolist() == [
        [f.force.z for f in m.contact_forces] for m in sent["/wbc_status"]
    ]
    assert bag["/cylinder_states"].field("cylinders.pressure_a").tolist() == [
        [c.pressure_a for c in m.cylinders] for m in sent["/cylinder_states"]
    ]
    assert [m.data for m in bag["/late_topic"].messages] == [f"message {k}" for k in range(COUNT)]
    assert bag.start_time_ns <= bag["/joint_states"].log_time_ns[0]
    assert abs(bag.start_time_ns * 1e-9 - time.time()) < 60.0  # log time is the system clock


def _output(process: subprocess.Popen) -> str:
    if process.poll() is None:
        return "(running)"
    return process.stdout.read()


@pytest.mark.timeout(30)
def test_a_type_that_is_not_installed_fails_before_creating_the_bag(tmp_path) -> None:
    executable = Path(get_package_prefix("curtainbot_bags")) / "lib" / "curtainbot_bags" / "bag_recorder"
    result = subprocess.run(
        [
            str(executable),
            "--ros-args",
            "-p",
            f"output_dir:={tmp_path}",
            "-p",
            "bag_name:=run",
            "-p",
            "topics:=[/x]",
            "-p",
            "types:=[nowhere_msgs/msg/Nothing]",
        ],
        capture_output=True,
        text=True,
        timeout=25,
    )
    assert result.returncode == 1
    assert "nowhere_msgs/msg/Nothing" in result.stderr
    assert not (tmp_path / "run").exists()


@pytest.mark.timeout(60)
def test_a_best_effort_publisher_gets_a_matching_subscription(ros_context, tmp_path) -> None:
    """A reliable subscription does not match a best-effort publisher (no message at all);
    the recorder sees the offer in the graph and subscribes best effort, as rosbag2 does."""
    import rclpy

    recorder = _start_recorder(tmp_path)
    node = rclpy.create_node("bag_best_effort", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    publisher = node.create_publisher(
        JointState, "/joint_states", QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    )
    try:
        assert spin_until(executor, lambda: publisher.get_subscription_count() > 0, 20.0), _output(recorder)
        time.sleep(0.2)  # the recorder's side of the match
        for k in range(20):
            publisher.publish(_message(JointState, k))
            executor.spin_once(timeout_sec=0.01)
        time.sleep(0.3)
    finally:
        recorder.send_signal(signal.SIGINT)
        code = recorder.wait(timeout=15)
        node.destroy_node()
    log = recorder.stdout.read()
    assert code == 0, log
    assert "BEST_EFFORT" in log
    bag = read_bag(tmp_path / "run")
    assert bag["/joint_states"].field("position")[:, 0].tolist() == [float(k) for k in range(20)]
    offered = read_index(tmp_path / "run").offered_qos["/joint_states"]  # kept for replay (and ros2 bag play)
    assert [q.reliability.name for q in offered] == ["BEST_EFFORT"]


@pytest.mark.timeout(60)
def test_with_sim_time_and_no_clock_the_graph_is_still_polled(ros_context, tmp_path) -> None:
    """In-process, on rclpy's Python executor (whose timers follow the node's clock): the
    graph poll runs on the steady clock, so an untyped topic is found before any /clock."""
    import rclpy

    recorder = BagRecorderNode(
        context=ros_context,
        parameter_overrides=[
            Parameter("use_sim_time", value=True),
            Parameter("output_dir", value=str(tmp_path)),
            Parameter("bag_name", value="run"),
            Parameter("topics", value=["/late_topic"]),
            Parameter("types", value=[""]),
            Parameter("graph_poll_period", value=0.1),
        ],
    )
    node = rclpy.create_node("bag_sim_time", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(recorder)
    executor.add_node(node)
    publisher = node.create_publisher(String, "/late_topic", 10)
    try:
        assert spin_until(executor, lambda: publisher.get_subscription_count() > 0, 10.0)
        publisher.publish(String(data="found"))
        spin_until(executor, lambda: "/late_topic" in recorder.writer.counts, 5.0)
    finally:
        recorder.close()
        executor.shutdown()
        recorder.destroy_node()
        node.destroy_node()
    assert [m.data for m in read_bag(tmp_path / "run")["/late_topic"].messages] == ["found"]
