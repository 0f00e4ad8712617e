"""The launch files start what run_graph starts.

launch and launch_ros are not installed here, so the launch files are checked in two steps
that together cover them: (1) each installed launch file only hands its graph's name to
generate_graph_launch_description (read from its syntax tree: no Node, no other call, no
launch import at module level, so nothing can be added there), and (2) the launch_ros
Nodes it builds (launch_nodes) run exactly run_graph's command lines, by launch_ros's rule
for the arguments we pass (launch_ros/actions/node.py, Jazzy: `cmd = [ExecutableInPackage]
+ arguments + ['--ros-args'] + ros_arguments + ['--ros-args']`, then `-r __node:=` only
with `name`, `--params-file` only with `parameters`, remappings only with `remappings`).
"""

from __future__ import annotations

import ast
import importlib.util
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_prefix, get_package_share_directory

from curtainbot_bringup.commands import PROCESS_ENVIRONMENT, SIGINT_TIMEOUT, SIGTERM_TIMEOUT, build_commands
from curtainbot_bringup.exceptions import GraphError
from curtainbot_bringup.graph import GRAPHS, Graph, GraphProcess, build_graph, planner_process, wbc_process
from curtainbot_bringup.launch_description import launch_nodes

LAUNCH_DIR = Path(get_package_share_directory("curtainbot_bringup")) / "launch"
# Node keyword arguments that would make launch_ros add to the command line.
COMMAND_LINE_KWARGS = {"name", "namespace", "parameters", "remappings", "arguments"}


def launch_ros_command(kwargs: dict) -> list[str]:
    """The command line launch_ros builds for a Node without name, namespace, parameters,
    remappings or arguments (see the module's docstring)."""
    assert not COMMAND_LINE_KWARGS & set(kwargs)
    executable = Path(get_package_prefix(kwargs["package"])) / "lib" / kwargs["package"] / kwargs["executable"]
    return [str(executable), "--ros-args", *kwargs["ros_arguments"], "--ros-args"]


def test_every_graph_has_a_launch_file_that_only_names_it() -> None:
    files = sorted(LAUNCH_DIR.glob("*.launch.py"))
    assert [f.name for f in files] == sorted(f"{name}.launch.py" for name in GRAPHS)
    for file in files:
        tree = ast.parse(file.read_text())
        imports = [n for n in ast.walk(tree) if isinstance(n, ast.Import | ast.ImportFrom)]
        assert [(getattr(i, "module", None), [a.name for a in i.names]) for i in imports] == [
            ("curtainbot_bringup.launch_description", ["generate_graph_launch_description"])
        ]
        calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call)]
        assert len(calls) == 1 and ast.unparse(calls[0]) == "generate_graph_launch_description(GRAPH)", file.name
        functions = [n for n in tree.body if isinstance(n, ast.FunctionDef)]
        assert [f.name for f in functions] == ["generate_launch_description"]
        assert ast.unparse(functions[0].body[-1]) == "return generate_graph_launch_description(GRAPH)"
        # Importable without launch: ros2 launch finds generate_launch_description, GRAPH names the file's graph.
        spec = importlib.util.spec_from_file_location(file.stem.replace(".", "_"), file)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        assert callable(module.generate_launch_description)
        assert f"{module.GRAPH}.launch.py" == file.name


def test_launch_nodes_run_the_command_lines_of_run_graph(hydraulics_sim) -> None:
    graphs = [
        build_graph("robot", overrides=["planner.rate=50", "hydraulics_driver.interface=virtual"]),
        Graph("test", (hydraulics_sim, wbc_process(True), planner_process(True))),
    ]
    for graph in graphs:
        commands = build_commands(graph)
        nodes = launch_nodes(graph)
        assert [n.name for n in nodes] == [c.name for c in commands] == graph.process_names
        for node, command in zip(nodes, commands, strict=True):
            assert launch_ros_command(node.kwargs) == [*command.argv, "--ros-args"]
            assert node.required == command.required
            assert node.kwargs["exec_name"] == command.name  # output prefixed with the process's name
            assert node.kwargs["additional_env"] == PROCESS_ENVIRONMENT
            assert float(node.kwargs["sigterm_timeout"]) == SIGINT_TIMEOUT  # launch: SIGINT, then SIGTERM after
            assert float(node.kwargs["sigkill_timeout"]) == SIGTERM_TIMEOUT


def test_launch_refuses_what_run_graph_refuses() -> None:
    missing = GraphProcess("machine", "curtainbot_no_sim", "machine", ("simulation",))
    with pytest.raises(GraphError, match="executable 'machine' of package 'curtainbot_no_sim' not found"):
        launch_nodes(Graph("test", (missing,)))
