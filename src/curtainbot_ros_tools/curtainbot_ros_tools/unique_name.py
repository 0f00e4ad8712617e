"""One node per name: a node that finds its fully qualified name already on the graph
refuses to start (two planners of one name both accepted and executed one goal)."""

from __future__ import annotations

import time

from rclpy.node import Node

from curtainbot_ros_tools.exceptions import DuplicateNodeError

DISCOVERY_WAIT = 2.0  # [s] wall clock: look at least this long
DISCOVERY_SETTLE = 1.0  # [s] and until the nodes seen have not changed for this long
DISCOVERY_MAX = 6.0  # [s] a lone node (or a graph that keeps changing) waits this long
POLL_PERIOD = 0.05  # [s]


def fully_qualified_name(name: str, namespace: str) -> str:
    return f"{namespace.rstrip('/')}/{name}"


def ensure_unique_node_name(
    node: Node,
    discovery_wait: float = DISCOVERY_WAIT,
    settle: float = DISCOVERY_SETTLE,
    max_wait: float = DISCOVERY_MAX,
) -> None:
    """Raise DuplicateNodeError when another node with `node`'s fully qualified name is on
    the graph. Discovery has no end signal and, on a loaded machine, a running graph's nodes
    come in over seconds (a fixed 1 s missed a running planner): look for `discovery_wait`,
    then until no node has come or gone for `settle`, at most `max_wait` [s]. Call it before
    the node spins (nothing of it has acted yet). Two nodes of one name started together may
    both refuse: neither runs, which is the safe side."""
    own = node.get_fully_qualified_name()
    start = time.monotonic()
    seen: set[str] = set()
    changed = start
    while True:
        names = [fully_qualified_name(name, ns) for name, ns in node.get_node_names_and_namespaces()]
        count = names.count(own)
        if count > 1:
            raise DuplicateNodeError(own, count)
        now = time.monotonic()
        others = set(names) - {own}
        if others != seen:
            seen, changed = others, now
        waited = now - start
        settled = bool(seen) and now - changed >= settle
        if waited >= max_wait or (waited >= discovery_wait and settled):
            return
        time.sleep(POLL_PERIOD)
