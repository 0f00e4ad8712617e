"""The graph checks with real rclpy over DDS on localhost: each node of its own context (its
own DDS participant), as separate processes would be."""

from __future__ import annotations

import contextlib
import time
from collections.abc import Iterator

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from ros_helpers import spin_until
from std_msgs.msg import Empty

from curtainbot_ros_tools.exceptions import DuplicateNodeError
from curtainbot_ros_tools.source_monitor import SourceMonitor
from curtainbot_ros_tools.unique_name import NameClaim, ensure_unique_node_name

pytestmark = [pytest.mark.ros, pytest.mark.timeout(120)]

DISCOVERY_TIMEOUT = 30.0  # [s] bounds on conditions, not expectations


@contextlib.contextmanager
def other_process(name: str, namespace: str = "") -> Iterator[Node]:
    """A node in a context of its own: another DDS participant, as in another process."""
    context = Context()
    rclpy.init(context=context)
    node = Node(name, namespace=namespace, context=context)
    try:
        yield node
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)


def wait_until(condition, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while not condition() and time.monotonic() < deadline:
        time.sleep(0.05)
    return condition()


def discovered(node: Node, fully_qualified: str) -> bool:
    return any(f"{ns.rstrip('/')}/{n}" == fully_qualified for n, ns in node.get_node_names_and_namespaces())


def test_a_second_node_of_a_name_refuses_to_start_and_names_it(ros_context) -> None:
    with other_process("planner_dup", "/robot"):
        second = Node("planner_dup", namespace="/robot", context=ros_context)
        try:
            with pytest.raises(DuplicateNodeError, match=r"node /robot/planner_dup is already on the graph \(2 nodes"):
                ensure_unique_node_name(second, discovery_wait=DISCOVERY_TIMEOUT)
        finally:
            second.destroy_node()


def test_the_same_name_in_another_namespace_and_a_lone_node_start(ros_context) -> None:
    with other_process("planner_ns", "/left") as left:
        alone = Node("planner_ns", namespace="/right", context=ros_context)
        try:
            # The other one is discovered first, so "no duplicate" is a real answer, not a short wait.
            assert wait_until(lambda: discovered(alone, "/left/planner_ns"), DISCOVERY_TIMEOUT)
            ensure_unique_node_name(alone, discovery_wait=0.5, max_wait=2.0)
            assert left.get_fully_qualified_name() == "/left/planner_ns"
        finally:
            alone.destroy_node()


def test_a_node_that_slipped_past_the_check_exits_on_the_older_claim(ros_context, capfd) -> None:
    """Discovery on a loaded machine can outlast the check before spinning: the younger of
    two running nodes of one name raises from its executor when the older's claim arrives,
    the older logs it once and runs on."""
    with other_process("planner_claim") as older_node:
        older = NameClaim(older_node)
        older_executor = SingleThreadedExecutor(context=older_node.context)
        older_executor.add_node(older_node)
        younger_node = Node("planner_claim", context=ros_context)
        younger = NameClaim(younger_node)  # no name check: as if discovery had missed the older
        executor = SingleThreadedExecutor(context=ros_context)
        executor.add_node(younger_node)
        try:
            deadline = time.monotonic() + DISCOVERY_TIMEOUT
            with pytest.raises(DuplicateNodeError, match=r"node /planner_claim is already on the graph"):
                while time.monotonic() < deadline:
                    executor.spin_once(timeout_sec=0.02)
                    older_executor.spin_once(timeout_sec=0.02)
            assert spin_until(older_executor, lambda: older.intruders, DISCOVERY_TIMEOUT)
            for _ in range(20):  # its claim again (latched) and its own: nothing more to say
                older_executor.spin_once(timeout_sec=0.02)
            assert len(older.intruders) == 1 and not younger.intruders
        finally:
            executor.shutdown()
            older_executor.shutdown()
            younger_node.destroy_node()
    errors = [line for line in capfd.readouterr().err.splitlines() if "a second node /planner_claim" in line]
    assert len(errors) == 1 and "[ERROR]" in errors[0] and "it exits, this one runs on" in errors[0]


class _SlowGraph:
    """A node whose graph comes in as on a loaded machine: another node after 0.4 s, the
    duplicate after 0.6 s (its participant discovered last)."""

    def __init__(self) -> None:
        self.start = time.monotonic()

    def get_fully_qualified_name(self) -> str:
        return "/planner"

    def get_node_names_and_namespaces(self) -> list[tuple[str, str]]:
        waited = time.monotonic() - self.start
        return [("planner", "/")] + [(n, "/") for n, at in (("wbc", 0.4), ("planner", 0.6)) if waited >= at]


def test_the_check_waits_until_the_graph_seen_has_settled() -> None:
    with pytest.raises(DuplicateNodeError, match="node /planner is already on the graph"):
        ensure_unique_node_name(_SlowGraph(), discovery_wait=0.2, settle=0.3, max_wait=30.0)


def test_a_lone_node_waits_its_longest() -> None:
    graph = _SlowGraph()
    graph.get_node_names_and_namespaces = lambda: [("planner", "/")]
    ensure_unique_node_name(graph, discovery_wait=0.1, settle=0.1, max_wait=0.5)
    assert time.monotonic() - graph.start >= 0.5


def test_a_second_publisher_gives_one_warning_per_episode_and_a_diagnostic(ros_context, capfd) -> None:
    monitored = Node("wbc_under_test", context=ros_context)
    listener = Node("diagnostics_listener", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(monitored)
    executor.add_node(listener)
    statuses: list[DiagnosticStatus] = []
    listener.create_subscription(
        DiagnosticArray,
        "diagnostics",
        lambda msg: statuses.extend(s for s in msg.status if s.name == "wbc_under_test: sources"),
        10,
    )
    monitor = SourceMonitor(monitored, ["source_test_a", "source_test_b"], period=0.1)
    try:
        with other_process("planner_one") as first:
            first.create_publisher(Empty, "source_test_a", 10)
            assert spin_until(executor, lambda: monitored.count_publishers("source_test_a") == 1, DISCOVERY_TIMEOUT)
            assert wait_until(lambda: discovered(monitored, "/planner_one"), DISCOVERY_TIMEOUT)
            for _ in range(5):
                monitor.check()
            assert not statuses  # one source: nothing to say
            with other_process("planner_two") as second:
                second.create_publisher(Empty, "source_test_a", 10)
                assert spin_until(
                    executor, lambda: any(s.level == DiagnosticStatus.WARN for s in statuses), DISCOVERY_TIMEOUT
                )
                warn = next(s for s in statuses if s.level == DiagnosticStatus.WARN)
                assert warn.message == "more than one publisher on source_test_a"
                assert {v.key: v.value for v in warn.values} == {"source_test_a": "2", "source_test_b": "0"}
                assert spin_until(executor, lambda: len(statuses) >= 4, DISCOVERY_TIMEOUT)  # repeated while it lasts
            assert spin_until(executor, lambda: statuses[-1].level == DiagnosticStatus.OK, DISCOVERY_TIMEOUT)
            ended = len(statuses)
            for _ in range(5):
                monitor.check()
            executor.spin_once(timeout_sec=0.2)
            assert len(statuses) == ended  # one OK when it ends, then silence
            assert statuses[-1].message == "one source per input"
    finally:
        monitor.destroy()
        executor.shutdown()
        monitored.destroy_node()
        listener.destroy_node()
    err = capfd.readouterr().err
    warnings = [line for line in err.splitlines() if "publishers on source_test_a" in line]
    assert len(warnings) == 1, err
    # The first source by name; the second may not be named yet when its endpoint is discovered.
    assert "[WARN]" in warnings[0] and "2 publishers on source_test_a (/planner_one, " in warnings[0]
    assert "/planner_two" in warnings[0] or "1 not yet named" in warnings[0]
    assert sum("source_test_a has one source again" in line for line in err.splitlines()) == 1
