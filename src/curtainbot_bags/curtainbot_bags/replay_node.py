"""`replay_bag`: a bag's messages back onto their topics at the recorded timing, as the
recorded bytes (no ros2 CLI needed), so that one node or the whole graph can be re-run on
recorded data.

    replay_bag BAG [--rate 2] [--topics '/trunk_target' '/joint_*'] [--exclude '/sim/*']
               [--clock] [--start 5] [--duration 10] [--delay 1] [--wait-for-subscribers 10]
               [--ros-args ...]

--clock also plays the recorded /clock (for nodes with use_sim_time). --delay waits before
the first message so that subscribers are matched (DDS discovery); --wait-for-subscribers
waits up to that long for a subscriber on every played topic. At the end, the replay waits
(--ack-timeout) until reliable subscribers acknowledged every message, so that none in
flight is lost when it exits. Publishers offer the QoS the bag recorded for the topic
(reliable, depth 1000 when none was recorded).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable

import rclpy
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.utilities import remove_ros_args

from curtainbot_bags.bag_reader import RawMessage, iter_raw, read_index
from curtainbot_bags.exceptions import BagsError
from curtainbot_bags.recorder_node import message_class
from curtainbot_bags.replay import CLOCK_TOPIC, ReplayOptions, ReplayStats, play, schedule
from curtainbot_ros_tools.node_process import ros_process


def replay_qos(offered: list) -> QoSProfile:
    """The QoS to publish a topic with: reliable, depth 1000, unless every recorded
    publisher offered best effort (then best effort) or transient local (then that)."""
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    if offered and all(q.reliability.name == "BEST_EFFORT" for q in offered):
        qos.reliability = ReliabilityPolicy.BEST_EFFORT
    if offered and all(q.durability.name == "TRANSIENT_LOCAL" for q in offered):
        qos.durability = DurabilityPolicy.TRANSIENT_LOCAL
    return qos


class BagReplayNode(Node):
    """Publishers for the bag's topics; `replay` plays the timeline on them."""

    def __init__(self, bag: str, options: ReplayOptions, **kwargs) -> None:
        super().__init__("bag_replay", **kwargs)
        self.bag, self.options = bag, options
        self.index = read_index(bag)
        self.publishers_by_topic = {}
        for topic, msgtype in self.index.types.items():
            if not options.plays(topic):
                continue
            try:
                qos = replay_qos(self.index.offered_qos[topic])
                self.publishers_by_topic[topic] = self.create_publisher(message_class(msgtype), topic, qos)
            except BagsError as error:
                self.get_logger().warning(f"not playing {topic}: {error}")
        if options.clock and CLOCK_TOPIC not in self.index.types:
            self.get_logger().warning(f"--clock: {bag} has no {CLOCK_TOPIC}")
        if not self.publishers_by_topic:
            raise BagsError(f"{bag}: no topic to play with these options")

    def all_subscribed(self) -> bool:
        return all(p.get_subscription_count() > 0 for p in self.publishers_by_topic.values())

    def publish_message(self, message: RawMessage) -> None:
        publisher = self.publishers_by_topic.get(message.topic)
        if publisher is not None:
            publisher.publish(message.data)  # serialized bytes, as recorded

    def replay(self, ack_timeout: float = 2.0, stopped: Callable[[], bool] = lambda: False) -> ReplayStats:
        """Play the timeline until its end or `stopped()`; then wait (up to ack_timeout per
        topic) until the reliable subscribers acknowledged everything, so that exiting loses
        no message in flight."""
        timeline = schedule(iter_raw(self.bag, self.publishers_by_topic), self.options, self.index.start_time_ns)
        stats = play(timeline, self.publish_message, stopped=lambda: stopped() or not rclpy.ok(context=self.context))
        for topic, publisher in self.publishers_by_topic.items():
            if not publisher.wait_for_all_acked(Duration(seconds=ack_timeout)):
                self.get_logger().warning(f"{topic}: not every subscriber acknowledged within {ack_timeout} s")
        return stats


def parse_args(argv: list[str]) -> tuple[argparse.Namespace, ReplayOptions]:
    parser = argparse.ArgumentParser(prog="replay_bag", description=__doc__.split("\n\n")[0])
    parser.add_argument("bag")
    parser.add_argument("--rate", type=float, default=1.0)
    parser.add_argument("--topics", nargs="*", default=[], help="fnmatch patterns to play (default: all)")
    parser.add_argument("--exclude", nargs="*", default=[], help="fnmatch patterns not to play")
    parser.add_argument("--clock", action="store_true", help="also play the recorded /clock")
    parser.add_argument("--start", type=float, default=0.0, help="[s] of the bag to skip")
    parser.add_argument("--duration", type=float, default=None, help="[s] of the bag to play")
    parser.add_argument("--delay", type=float, default=1.0, help="[s] to wait before playing (DDS discovery)")
    parser.add_argument(
        "--wait-for-subscribers",
        type=float,
        default=0.0,
        metavar="SECONDS",
        help="before playing, wait up to this long until every played topic has a subscriber",
    )
    parser.add_argument(
        "--ack-timeout",
        type=float,
        default=5.0,
        help="[s] to wait at the end for reliable subscribers' acknowledgments",
    )
    args = parser.parse_args(argv)
    options = ReplayOptions(args.rate, tuple(args.topics), tuple(args.exclude), args.clock, args.start, args.duration)
    return args, options


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv if argv is None else argv
    args, options = parse_args(remove_ros_args(argv)[1:])
    with ros_process(argv) as stop:
        node = None
        try:
            node = BagReplayNode(args.bag, options)
            stop.interrupts = False  # from here a stop ends the replay's loops (the acks still waited for)
            started = time.monotonic()
            while not stop.is_set() and (
                time.monotonic() < started + args.delay
                or (time.monotonic() < started + args.wait_for_subscribers and not node.all_subscribed())
            ):
                rclpy.spin_once(node, timeout_sec=0.05)
            stats = node.replay(args.ack_timeout, stopped=stop.is_set)
            counts = ", ".join(f"{t} {n}" for t, n in sorted(stats.published.items()))
            node.get_logger().info(f"played {counts or 'nothing'}; latest {stats.late * 1e3:.1f} ms behind schedule")
        except BagsError as error:
            print(f"replay_bag: {error}", file=sys.stderr)
            return 1
        finally:
            if node is not None:
                node.destroy_node()
    return 0


if __name__ == "__main__":
    sys.exit(main())
