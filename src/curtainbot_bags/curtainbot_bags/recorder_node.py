"""The `bag_recorder` node: the graph's topics into a rosbag2 MCAP bag, as bytes.

Subscriptions take serialized messages (raw=True), so nothing is decoded; the log time is
the receive time on the system clock, as rosbag2's recorder does (the recorded /clock
keeps the simulation time). Topics with a configured type are subscribed at once (a
publisher that appears later is matched by DDS, no message lost to discovery); the others
are looked up in the graph every graph_poll_period until a publisher shows their type.
Reliable, keep-last qos_depth by default; a topic whose publishers are all best effort or
all transient local gets a matching subscription, as rosbag2 adapts its QoS.
SIGINT and SIGTERM only set a flag (no exception can cut a write in half); the loop then
closes the bag, so the file is valid after either signal.
"""

from __future__ import annotations

import importlib
import sys
import time
from pathlib import Path

from rclpy.clock import Clock, ClockType
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

from curtainbot_bags.bag_writer import BagWriter
from curtainbot_bags.exceptions import BagsError
from curtainbot_bags.recording_config import (
    NODE_NAME,
    RecordingConfig,
    default_recording_config_path,
    load_recording_config,
    validate,
)
from curtainbot_ros_tools.node_process import ros_process, spin_until_stopped


def message_class(msgtype: str) -> type:
    """The rclpy message class of `pkg/msg/Name`; BagsError if it is not importable here."""
    package, _, name = msgtype.partition("/msg/")
    try:
        return getattr(importlib.import_module(f"{package}.msg"), name)
    except (ImportError, AttributeError, ValueError) as error:
        raise BagsError(f"message type {msgtype!r} is not installed here: {error}") from error


def _qos_time(duration) -> QosTime:
    nanoseconds = int(duration.nanoseconds)
    return QosTime(nanoseconds // 1_000_000_000, nanoseconds % 1_000_000_000)


def offered_qos(profile: QoSProfile) -> Qos:
    """rclpy's QoS of a publisher as rosbags stores it (offered_qos_profiles)."""

    def member(enum, value, fallback):
        return enum.__members__.get(value.name, fallback)

    return Qos(
        history=member(QosHistory, profile.history, QosHistory.UNKNOWN),
        depth=int(profile.depth),
        reliability=member(QosReliability, profile.reliability, QosReliability.UNKNOWN),
        durability=member(QosDurability, profile.durability, QosDurability.UNKNOWN),
        deadline=_qos_time(profile.deadline),
        lifespan=_qos_time(profile.lifespan),
        liveliness=member(QosLiveliness, profile.liveliness, QosLiveliness.UNKNOWN),
        liveliness_lease_duration=_qos_time(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions),
    )


def bag_path(config: RecordingConfig, now: float | None = None) -> Path:
    name = config.bag_name or time.strftime("curtainbot_%Y%m%dT%H%M%SZ", time.gmtime(now))
    return Path(config.output_dir) / name


class BagRecorderNode(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__(NODE_NAME, **kwargs)
        defaults = load_recording_config(default_recording_config_path())
        declared = {}
        for name in ("output_dir", "bag_name", "storage", "qos_depth", "graph_poll_period"):
            declared[name] = self.declare_parameter(name, getattr(defaults, name)).value
        for name in ("topics", "types"):  # an empty list needs its type spelled out
            default = list(getattr(defaults, name)) or Parameter.Type.STRING_ARRAY
            declared[name] = tuple(self.declare_parameter(name, default).value or ())
        self.config = validate(RecordingConfig(**declared))
        for msgtype in filter(None, self.config.types):
            message_class(msgtype)  # a type that is not installed fails here, before the bag exists
        self.writer = BagWriter(bag_path(self.config), self.config.storage)
        self._added: set[str] = set()  # topics with a connection in the bag
        self._warned: set[str] = set()  # topics with publishers of another type (said once)
        self._recorded_topics: dict[str, tuple[str, QoSProfile, object]] = {}  # topic -> (type, qos, subscription)
        self._generation: dict[str, int] = {}  # topic -> number of its current subscription
        self._retired: list[object] = []  # replaced subscriptions, kept until the node goes
        self._pending = [topic for topic, msgtype in self.config.topic_types().items() if not msgtype]
        for topic, msgtype in self.config.topic_types().items():
            if msgtype:
                self._subscribe(topic, msgtype, self._default_qos())
        # The graph is polled on the steady clock: with use_sim_time and no /clock yet, a timer on
        # the node's clock would never fire.
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(self.config.graph_poll_period, self.graph_callback, clock=steady)
        self.get_logger().info(
            f"recording {len(self.config.topics)} topics into {self.writer.path} ({self.config.storage})"
        )

    def _default_qos(self) -> QoSProfile:
        return QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=self.config.qos_depth,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.VOLATILE,
        )

    def _subscribe(self, topic: str, msgtype: str, qos: QoSProfile) -> None:
        """Subscribe (again, with another QoS). A replaced subscription is retired, not
        destroyed: the events executor may still hold an event of it (the incompatible-QoS
        event that comes with the publisher that made us change), and destroying it under
        that event ends the process; its messages are dropped instead."""
        previous = self._recorded_topics.get(topic)
        if previous is not None:
            self._retired.append(previous[2])
        generation = self._generation[topic] = self._generation.get(topic, 0) + 1
        subscription = self.create_subscription(
            message_class(msgtype),
            topic,
            lambda data, t=topic, m=msgtype, g=generation: self.message_callback(t, m, data, g),
            qos,
            raw=True,
        )
        self._recorded_topics[topic] = (msgtype, qos, subscription)

    def message_callback(self, topic: str, msgtype: str, data: bytes, generation: int = 0) -> None:
        log_time = time.time_ns()
        if generation and generation != self._generation[topic]:
            return  # a retired subscription (a transient-local one may still deliver)
        try:
            if topic not in self._added:  # the bag's connection, with the QoS its publishers offer
                self.writer.add_topic(topic, msgtype, self._offered(topic))
                self._added.add(topic)
            self.writer.write(topic, msgtype, log_time, data)
        except (BagsError, OSError, ValueError) as error:  # one message lost, not the recording
            if topic not in self._warned:
                self.get_logger().error(f"{topic}: cannot record ({error}); dropping its messages")
                self._warned.add(topic)

    def _offered(self, topic: str) -> tuple[Qos, ...]:
        """The QoS the topic's publishers offer, for the bag (none when the graph cannot say)."""
        try:
            return tuple(offered_qos(info.qos_profile) for info in self.get_publishers_info_by_topic(topic))
        except (AttributeError, ValueError, TypeError) as error:
            self.get_logger().warning(f"{topic}: publishers' QoS unknown ({error}); stored without")
            return ()

    def graph_callback(self) -> None:
        """Subscribe the topics whose type the graph now shows; match the publishers' QoS."""
        if self._pending:
            known = dict(self.get_topic_names_and_types())
            for topic in list(self._pending):
                types = known.get(topic)
                if types:
                    if len(types) > 1:
                        self.get_logger().warning(f"{topic} has several types {types}: recording {types[0]}")
                    self._pending.remove(topic)
                    self._subscribe(topic, types[0], self._default_qos())
        for topic, (msgtype, qos, _) in list(self._recorded_topics.items()):
            infos = self.get_publishers_info_by_topic(topic)
            offered = [info for info in infos if info.topic_type == msgtype]
            if not offered:
                continue
            if len(offered) < len(infos) and topic not in self._warned:
                self.get_logger().warning(f"{topic}: publishers of another type than {msgtype} are not recorded")
                self._warned.add(topic)
            adapted = self._adapted_qos(offered)
            if (adapted.reliability, adapted.durability) != (qos.reliability, qos.durability):
                self.get_logger().info(f"{topic}: subscribing {adapted.reliability.name} {adapted.durability.name}")
                self._subscribe(topic, msgtype, adapted)

    def _adapted_qos(self, infos) -> QoSProfile:
        """Reliable unless a publisher is best effort; transient local only if every one is."""
        qos = self._default_qos()
        if any(info.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for info in infos):
            qos.reliability = ReliabilityPolicy.BEST_EFFORT
        if all(info.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for info in infos):
            qos.durability = DurabilityPolicy.TRANSIENT_LOCAL
        return qos

    def close(self) -> None:
        """Close the bag (valid from here on) and log what it holds."""
        if self.writer.is_open:
            self.writer.close()
            counts = ", ".join(f"{topic} {count}" for topic, count in sorted(self.writer.counts.items()))
            self.get_logger().info(f"closed {self.writer.path}: {counts or 'no messages'}")


def make_executor():
    """rclpy's C++ events executor (several times less CPU per message than the Python
    SingleThreadedExecutor) where this rclpy has it, else the single-threaded one."""
    try:
        from rclpy.experimental import EventsExecutor
    except ImportError:
        return SingleThreadedExecutor()
    return EventsExecutor()


def main(args: list[str] | None = None) -> int:
    with ros_process(args) as stop:
        node = None
        try:
            node = BagRecorderNode()
            spin_until_stopped(node, stop, make_executor())
        except BagsError as error:
            print(f"bag_recorder: {error}", file=sys.stderr)
            return 1
        finally:
            if node is not None:
                node.close()
                node.destroy_node()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
