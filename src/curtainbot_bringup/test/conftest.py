"""Fixtures of the bringup tests: an rclpy probe node, the installed run_graph, the existing
stand-in for curtainbot_sim's machine process, and an independent reading of the parameter
files (yaml and a flattening of its own, not the package's code). Fixtures, not imports:
another package's conftest is on pytest's pythonpath under the same module name."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from pathlib import Path

import pytest
import yaml
from ament_index_python.packages import get_package_prefix, get_package_share_directory

from curtainbot_bringup.graph import HYDRAULICS_PARAMETERS, GraphProcess


@pytest.fixture(scope="session")
def run_graph() -> Path:
    return Path(get_package_prefix("curtainbot_bringup")) / "lib" / "curtainbot_bringup" / "run_graph"


@pytest.fixture(scope="session")
def hydraulics_sim() -> GraphProcess:
    """curtainbot_hydraulics' hydraulics_sim: the driver and the simulated motion controllers
    in one process, two nodes, as curtainbot_sim's `machine` (which does not exist yet)."""
    return GraphProcess(
        name="machine",
        package="curtainbot_hydraulics",
        executable="hydraulics_sim",
        nodes=("simulated_machine", "hydraulics_driver"),
        parameter_files=(HYDRAULICS_PARAMETERS,),
        parameters={"use_sim_time": True},
    )


@pytest.fixture(scope="session")
def file_parameters() -> Callable[[str, str, str], dict[str, object]]:
    """file_parameters(package, path, node): what the installed parameter file
    share/<package>/<path> sets for `node`, with dotted names."""

    def flatten(tree: Mapping, prefix: str = "") -> dict[str, object]:
        out: dict[str, object] = {}
        for key, value in tree.items():
            out.update(flatten(value, f"{prefix}{key}.") if isinstance(value, Mapping) else {f"{prefix}{key}": value})
        return out

    def read(package: str, path: str, node: str) -> dict[str, object]:
        content = yaml.safe_load((Path(get_package_share_directory(package)) / path).read_text())
        return flatten(content[node]["ros__parameters"])

    return read


@pytest.fixture
def probe(ros_context) -> Iterator[tuple]:
    """A node of the test's own and its executor, to look at a running graph over DDS."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    node = Node("bringup_probe", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    try:
        yield node, executor
    finally:
        executor.shutdown()
        node.destroy_node()
