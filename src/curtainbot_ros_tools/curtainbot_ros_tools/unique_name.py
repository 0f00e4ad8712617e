"""One node per name: a node that finds its fully qualified name already on the graph
refuses to start (two planners of one name both accepted and executed one goal), and a
node that slipped past that check exits as soon as it hears the older instance's claim."""

from __future__ import annotations

import os
import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from curtainbot_msgs.msg import NodeInstance
from curtainbot_ros_tools.exceptions import DuplicateNodeError

DISCOVERY_WAIT = 2.0  # [s] wall clock: look at least this long
DISCOVERY_SETTLE = 1.0  # [s] and until the nodes seen have not changed for this long
DISCOVERY_MAX = 6.0  # [s] a lone node (or a graph that keeps changing) waits this long
POLL_PERIOD = 0.05  # [s]
CLAIM_PERIOD = 1.0  # [s] wall clock: the claim again (Fast DDS may not give a late reader the latched one)


CLAIM_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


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


class NameClaim:
    """The node's claim on its name (`~/instance`: latched, again every `period` [s] of wall
    clock and at once to a new intruder), and the tie-break when another instance's claim
    arrives: the later started (then the larger id) raises DuplicateNodeError from its
    executor, the older logs the intruder once and runs on. The node's subscription and
    timer hold the claim for the node's life."""

    def __init__(self, node: Node, period: float = CLAIM_PERIOD) -> None:
        self._node = node
        self._own = NodeInstance(instance_id=list(os.urandom(16)))
        self._own.started.sec, self._own.started.nanosec = divmod(time.time_ns(), 1_000_000_000)
        self._intruders: set[bytes] = set()
        self._publisher = node.create_publisher(NodeInstance, "~/instance", CLAIM_QOS)
        self._publisher.publish(self._own)
        node.create_subscription(NodeInstance, "~/instance", self._on_claim, CLAIM_QOS)
        node.create_timer(period, self._announce, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _announce(self) -> None:
        self._publisher.publish(self._own)

    def _on_claim(self, other: NodeInstance) -> None:
        other_id = bytes(other.instance_id)
        if other_id == bytes(self._own.instance_id):
            return
        name = self._node.get_fully_qualified_name()
        if _order(other) < _order(self._own):
            raise DuplicateNodeError(name, 2)
        if other_id not in self._intruders:
            self._intruders.add(other_id)
            self._announce()
            instance = other_id.hex()[:8]
            self._node.get_logger().error(
                f"a second node {name} started beside this one (instance {instance}): it exits, this one runs on"
            )

    @property
    def intruders(self) -> frozenset[bytes]:
        """The ids of the younger instances of this name heard so far."""
        return frozenset(self._intruders)


def _order(claim: NodeInstance) -> tuple[int, int, bytes]:
    return claim.started.sec, claim.started.nanosec, bytes(claim.instance_id)


def claim_unique_node_name(node: Node) -> NameClaim:
    """Claim the node's name, then check the graph for it before the node spins (see
    ensure_unique_node_name); the claim keeps watching while the node spins."""
    claim = NameClaim(node)
    ensure_unique_node_name(node)
    return claim
