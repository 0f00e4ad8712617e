"""The graph rule every simulated run checks: no node but the recorder reads the simulation's
truth. Over DDS on localhost, each node in a context of its own (another process's participant)."""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator

import pytest
import rclpy
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rclpy.node import Node

from curtainbot_bringup.graph_probe import truth_subscribers

pytestmark = [pytest.mark.ros, pytest.mark.timeout(90)]

DISCOVERY_TIMEOUT = 30.0  # [s] a bound, not an expectation


@contextlib.contextmanager
def subscriber(name: str, topic: str) -> Iterator[Node]:
    context = Context()
    rclpy.init(context=context)
    node = Node(name, context=context)
    node.create_subscription(Odometry, topic, lambda _: None, 1)
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)


def test_a_controller_subscribed_to_the_truth_is_named_and_the_recorder_is_not(probe) -> None:
    node, _ = probe
    with (
        subscriber("probe_recorder", "/sim/base_state"),
        subscriber("probe_controller", "/sim/base_state"),
        subscriber("probe_estimate_reader", "/base_state"),
    ):
        deadline = time.monotonic() + DISCOVERY_TIMEOUT
        subscribers = node.get_subscriptions_info_by_topic
        while len(subscribers("/sim/base_state")) < 2 or not subscribers("/base_state"):
            assert time.monotonic() < deadline, "the subscribers were not discovered"
            time.sleep(0.05)
        found = truth_subscribers(node, allowed=("/probe_recorder",))
    assert found == {"/sim/base_state": ["/probe_controller"]}
