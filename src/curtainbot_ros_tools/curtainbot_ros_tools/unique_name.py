"""One node per name: a node that finds its fully qualified name already on the graph
refuses to start (two planners of one name both accepted and executed one goal)."""

from __future__ import annotations

import time

from rclpy.node import Node

from curtainbot_ros_tools.exceptions import DuplicateNodeError

DISCOVERY_WAIT = 1.0  # [s] wall clock: Fast DDS on localhost discovers a running participant in ~0.1-0.5 s
POLL_PERIOD = 0.05  # [s]


def fully_qualified_name(name: str, namespace: str) -> str:
    return f"{namespace.rstrip('/')}/{name}"


def ensure_unique_node_name(node: Node, discovery_wait: float = DISCOVERY_WAIT) -> None:
    """Raise DuplicateNodeError when another node with `node`'s fully qualified name is on
    the graph, looking for `discovery_wait` [s] of wall time (discovery takes that long).
    Call it before the node spins (nothing of it has acted yet). Two nodes of one name
    started together may both refuse: neither runs, which is the safe side."""
    own = node.get_fully_qualified_name()
    deadline = time.monotonic() + discovery_wait
    while True:
        count = sum(1 for name, ns in node.get_node_names_and_namespaces() if fully_qualified_name(name, ns) == own)
        if count > 1:
            raise DuplicateNodeError(own, count)
        if time.monotonic() >= deadline:
            return
        time.sleep(POLL_PERIOD)
