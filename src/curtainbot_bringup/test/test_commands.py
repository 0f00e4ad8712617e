"""The command lines mean what the graphs describe, read back by rcl itself: each process's
arguments initialize an rclpy context, a node of the process's name declares every
parameter it is given, and the values are compared with the installed files (read here with
yaml) and the description. Problems are refused before anything starts, each named."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import rclpy
from ament_index_python.packages import get_package_share_directory
from rclpy.context import Context
from rclpy.node import Node

from curtainbot_bringup.commands import ProcessCommand, build_command, build_commands, format_value
from curtainbot_bringup.exceptions import GraphError
from curtainbot_bringup.graph import (
    PLANNER_PARAMETERS,
    WBC_CONFIG,
    Graph,
    GraphProcess,
    apply_overrides,
    build_graph,
    planner_process,
    sim_graph,
    wbc_process,
)


def plain(value: object) -> object:
    """A parameter value as plain Python (rclpy may give arrays for lists)."""
    return value if isinstance(value, bool | int | float | str) else list(value)


def share(package: str, path: str) -> str:
    return str(Path(get_package_share_directory(package)) / path)


def parameters_seen_by_rcl(command: ProcessCommand) -> dict[str, dict[str, object]]:
    """Per node of the process: its final name and the parameters rcl hands it from argv."""
    context = Context()
    rclpy.init(args=command.argv, context=context)
    seen = {}
    try:
        for name in command.nodes:
            # A one-node process is renamed by its arguments: create it under another name.
            node = Node(
                "unnamed" if len(command.nodes) == 1 else name,
                context=context,
                automatically_declare_parameters_from_overrides=True,
                start_parameter_services=False,
            )
            seen[node.get_name()] = {n: plain(p.value) for n, p in node._parameters.items()}
            node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
    return seen


def test_robot_graph_gives_each_node_its_files_parameters_and_overrides(file_parameters) -> None:
    graph = build_graph("robot", overrides=["planner.rate=50", "hydraulics_driver.interface=virtual"])
    seen = {}
    for command in build_commands(graph):
        seen.update(parameters_seen_by_rcl(command))
    assert set(seen) == {"hydraulics_driver", "base_estimator", "wbc", "planner"}
    assert seen["base_estimator"]["estimation_config"] == share("curtainbot_estimation", "config/estimation.yaml")

    planner_file = file_parameters("curtainbot_planner", "config/planner.yaml", "planner")
    assert len(planner_file) > 50  # nested sections flattened: gait.pattern, task.phases.dock.timeout, ...
    assert {k: v for k, v in seen["planner"].items() if k in planner_file and k != "rate"} == {
        k: plain(v) for k, v in planner_file.items() if k != "rate"
    }
    assert seen["planner"]["rate"] == 50.0 and isinstance(seen["planner"]["rate"], float)  # 50 -> 50.0: a double

    driver_file = file_parameters("curtainbot_hydraulics", "config/hydraulics.yaml", "hydraulics_driver")
    for name, value in driver_file.items():
        if name not in ("interface", "channels"):
            assert seen["hydraulics_driver"][name] == plain(value), name
    # The description's socketcan and channels beat the file; the override beats the description.
    assert seen["hydraulics_driver"]["interface"] == "virtual"
    assert seen["hydraulics_driver"]["channels"] == ["can0", "can1", "can2"]

    # wbc.yaml is not a parameter file: the node is given its path (and robot.yaml's).
    assert seen["wbc"]["wbc_config"] == share("curtainbot_wbc", "config/wbc.yaml")
    assert seen["wbc"]["robot_config"] == share("curtainbot_model", "config/robot.yaml")
    assert "rate" not in seen["wbc"]  # the node's default, from wbc.yaml
    assert all(not node.get("use_sim_time", False) for node in seen.values())  # the robot's wall clock


def test_sim_time_reaches_every_node_of_a_process_with_several(hydraulics_sim) -> None:
    graph = Graph("test", (hydraulics_sim, wbc_process(True), planner_process(True)))
    commands = build_commands(apply_overrides(graph, ["hydraulics_driver.bitrate=5e5"]))
    machine = commands[0]
    assert "__node:=" not in " ".join(machine.argv)  # two nodes: their own names, no rename
    seen = parameters_seen_by_rcl(machine)
    assert seen["simulated_machine"]["use_sim_time"] is True
    assert seen["hydraulics_driver"]["use_sim_time"] is True
    assert seen["hydraulics_driver"]["bitrate"] == 500000  # an int parameter: 5e5 -> 500000
    assert "bitrate" not in seen["simulated_machine"]  # an override reaches its node only
    for command in commands[1:]:
        assert all(node["use_sim_time"] is True for node in parameters_seen_by_rcl(command).values())


@pytest.mark.parametrize(
    "value",
    [True, False, 7, -3, 2.5, 1e-6, math.inf, "true", "1.0", "it's", "/a b/c.yaml", "", ["can0", "can1"], [0.5, 1.0]],
    ids=repr,
)
def test_values_keep_their_type_through_rcl(value) -> None:
    arguments = ("-r", "__node:=n", "-p", f"n:x:={format_value(value)}")
    command = ProcessCommand("p", "pkg", "exe", Path("exe"), arguments, ("n",), True)
    read = parameters_seen_by_rcl(command)["n"]["x"]
    assert read == value and type(read) is type(value)


def test_overrides_are_checked_against_the_files_and_the_description() -> None:
    nodes = r"\['hydraulics_driver', 'base_estimator', 'wbc', 'planner'\]"
    with pytest.raises(GraphError, match=rf"no node 'foo' \(nodes: {nodes}\)"):
        build_graph("robot", overrides=["foo.rate=1.0"])
    with pytest.raises(GraphError) as error:
        build_commands(build_graph("robot", overrides=["planner.rat=5.0", "wbc.rate=fast", "wbc.xyz=1"]))
    problems = error.value.problems  # in the graph's order: wbc, then planner
    assert len(problems) == 3
    assert "override wbc.rate: 'fast' (str) is not a float" in problems[0]
    assert "override wbc.xyz: node 'wbc' has no parameter 'xyz'" in problems[1] and "stale_timeout" in problems[1]
    assert "override planner.rat: node 'planner' has no parameter 'rat' (did you mean rate?)" in problems[2]
    for malformed in ("planner.rate", "rate=5.0", "planner.rate=", ".rate=1"):
        with pytest.raises(GraphError, match=r"expected NODE\.PARAM=VALUE"):
            build_graph("robot", overrides=[malformed])


def test_a_file_that_is_not_a_parameter_file_of_its_nodes_is_refused() -> None:
    # config/wbc.yaml is the controller's own file: the wbc node reads it by path.
    wrong = GraphProcess("wbc", "curtainbot_wbc", "wbc", ("wbc",), parameter_files=(WBC_CONFIG,))
    with pytest.raises(GraphError, match=r"wbc.yaml is not a ROS parameter file of node\(s\) \['wbc'\]"):
        build_command(wrong)
    # A real parameter file, of another node.
    other = GraphProcess("wbc", "curtainbot_wbc", "wbc", ("wbc",), parameter_files=(PLANNER_PARAMETERS,))
    with pytest.raises(GraphError, match=r"planner.yaml is not a ROS parameter file .*top-level keys: \['planner'\]"):
        build_command(other)


def test_missing_executables_are_named_before_anything_starts() -> None:
    graph = sim_graph(record="/tmp/unused")
    missing = (
        GraphProcess("machine", "curtainbot_no_sim", "machine", ("simulation",)),
        GraphProcess("recorder", "curtainbot_no_bags", "bag_recorder", ("bag_recorder",)),
    )
    with pytest.raises(GraphError) as error:
        build_commands(Graph("sim", (*graph.processes[1:3], *missing)))
    problems = error.value.problems
    assert len(problems) == 2, problems  # wbc and planner resolve; each missing package is reported once
    assert "process 'machine': executable 'machine' of package 'curtainbot_no_sim' not found" in problems[0]
    assert "process 'recorder': executable 'bag_recorder' of package 'curtainbot_no_bags' not found" in problems[1]
    absent = GraphProcess("wbc", "curtainbot_wbc", "no_such_node", ("wbc",))
    with pytest.raises(GraphError, match=r"not found: no executable .*/lib/curtainbot_wbc/no_such_node"):
        build_command(absent)
