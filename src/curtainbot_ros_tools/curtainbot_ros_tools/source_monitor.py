"""One source per topic: a node's command inputs are watched for a second publisher (a
second planner, a console left publishing, a replayed bag), which nothing else notices.

    self.sources = SourceMonitor(self, ("trunk_target", "end_effector_target"))

Once a second (wall-clock) it counts the publishers of each topic. When a topic has more
than one, it logs one WARN naming them (one INFO when the episode ends) and publishes a
`<node>: sources` status on `diagnostics`: WARN at the start and every check while it
lasts, OK once when it ends. Nothing is published while every topic has one source or
none. Topics are expanded with the node's namespace (remappings are not applied).
"""

from __future__ import annotations

from collections.abc import Iterable

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from curtainbot_ros_tools.source_episodes import SourceEpisodes, SourceEvent

CHECK_PERIOD = 1.0  # [s] wall clock: discovery itself takes a fraction of a second


class SourceMonitor:
    def __init__(self, node: Node, topics: Iterable[str], period: float = CHECK_PERIOD) -> None:
        self.node = node
        self.episodes = SourceEpisodes(topics)
        self.status_name = f"{node.get_name()}: sources"
        self._publisher = node.create_publisher(DiagnosticArray, "diagnostics", 10)
        # Steady time: the check must go on when the simulated clock stops.
        self._timer = node.create_timer(period, self.check, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def check(self) -> list[SourceEvent]:
        """Count the publishers now; log and publish what changed (also called by the timer)."""
        counts = {topic: self.node.count_publishers(topic) for topic in self.episodes.topics}
        events = self.episodes.update(counts)
        logger = self.node.get_logger()
        for event in events:
            if event.started:
                logger.warning(
                    f"{event.publishers} publishers on {event.topic} ({', '.join(self._sources(event.topic))}): "
                    "one source expected; a second one is not ignored, it is mixed in"
                )
            else:
                logger.info(f"{event.topic} has one source again ({event.publishers} publisher(s))")
        if self.episodes.doubled or events:
            self._publish()
        return events

    def _sources(self, topic: str) -> list[str]:
        infos = self.node.get_publishers_info_by_topic(topic)  # expanded as count_publishers does
        # An endpoint can be discovered before its node's name (rmw's "_NODE_NAME_UNKNOWN_").
        known = sorted(f"{i.node_namespace.rstrip('/')}/{i.node_name}" for i in infos if "UNKNOWN" not in i.node_name)
        unnamed = len(infos) - len(known)
        return known + ([f"{unnamed} not yet named"] if unnamed else [])

    def _publish(self) -> None:
        doubled = self.episodes.doubled
        status = DiagnosticStatus(name=self.status_name, hardware_id="curtainbot")
        if doubled:
            status.level = DiagnosticStatus.WARN
            status.message = "more than one publisher on " + ", ".join(sorted(doubled))
        else:
            status.level, status.message = DiagnosticStatus.OK, "one source per input"
        status.values = [KeyValue(key=topic, value=str(n)) for topic, n in self.episodes.counts.items()]
        array = DiagnosticArray()
        array.header.stamp = self.node.get_clock().now().to_msg()
        array.status = [status]
        self._publisher.publish(array)

    def destroy(self) -> None:
        self.node.destroy_timer(self._timer)
        self.node.destroy_publisher(self._publisher)
