"""Looking at a running graph over DDS (rclpy): which nodes are up, what parameters they have.

For tests and scenarios that start a graph with GraphRunner and must wait until it is up
before they drive it, or check that it runs with the parameters of its files.
"""

from __future__ import annotations

import time
from collections.abc import Iterable

from rcl_interfaces.srv import GetParameters, ListParameters
from rclpy.executors import Executor
from rclpy.node import Node
from rclpy.parameter import parameter_value_to_python


def wait_for_nodes(node: Node, names: Iterable[str], timeout: float) -> set[str]:
    """Wait until every node in `names` (plain or fully qualified: 'wbc', '/wbc') is
    discovered, or `timeout` [s] passes; return the names still missing."""
    wanted = {n if n.startswith("/") else f"/{n}" for n in names}
    deadline = time.monotonic() + timeout
    while True:
        seen = {f"{ns.rstrip('/')}/{name}" for name, ns in node.get_node_names_and_namespaces()}
        missing = wanted - seen
        if not missing or time.monotonic() >= deadline:
            return {m.lstrip("/") for m in missing}
        time.sleep(0.05)


TRUTH_PREFIX = "/sim/"  # the simulation's ground truth: for judging runs, never for control


UNKNOWN_NAME = "_NODE_NAME_UNKNOWN_"  # rmw's name of an endpoint whose node info has not arrived


def truth_subscribers(node: Node, allowed: Iterable[str], timeout: float = 10.0) -> dict[str, list[str]]:
    """The nodes other than `allowed` (fully qualified) subscribed to a topic of the simulation's
    truth, by topic: what the graph must never have (a controller that reads the simulator's
    truth would pass in simulation and fail on the machine). An endpoint is discovered before
    its node's name: unnamed ones are waited for up to `timeout` [s], then reported as such."""
    allowed = set(allowed)
    deadline = time.monotonic() + timeout
    while True:
        found: dict[str, list[str]] = {}
        for topic, _ in node.get_topic_names_and_types():
            if not topic.startswith(TRUTH_PREFIX):
                continue
            for info in node.get_subscriptions_info_by_topic(topic):
                name = f"{info.node_namespace.rstrip('/')}/{info.node_name}"
                if name not in allowed:
                    found.setdefault(topic, []).append(name)
        unnamed = any(UNKNOWN_NAME in name for names in found.values() for name in names)
        if not unnamed or time.monotonic() >= deadline:
            return found
        time.sleep(0.05)


def _call(executor: Executor, client, request, deadline: float):
    future = client.call_async(request)
    while not future.done() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    if not future.done():
        raise TimeoutError(f"no answer from {client.srv_name}")
    return future.result()


def read_parameters(node: Node, executor: Executor, remote_node: str, timeout: float) -> dict[str, object]:
    """Every parameter of `remote_node` (dotted names) with its value, through its
    list_parameters and get_parameters services; `node` must be added to `executor`.
    TimeoutError when they do not answer within `timeout` [s]."""
    deadline = time.monotonic() + timeout
    lister = node.create_client(ListParameters, f"{remote_node}/list_parameters")
    getter = node.create_client(GetParameters, f"{remote_node}/get_parameters")
    try:
        while not (lister.service_is_ready() and getter.service_is_ready()):
            if time.monotonic() >= deadline:
                raise TimeoutError(f"{remote_node}: parameter services not available within {timeout} s")
            executor.spin_once(timeout_sec=0.05)
        names = list(_call(executor, lister, ListParameters.Request(), deadline).result.names)
        values = _call(executor, getter, GetParameters.Request(names=names), deadline).values
        return {name: parameter_value_to_python(value) for name, value in zip(names, values, strict=True)}
    finally:
        node.destroy_client(lister)
        node.destroy_client(getter)
