"""The graphs for `ros2 launch` (the robot's PC): launch_ros Nodes built from the same
command lines as run_graph's.

Each process becomes `launch_ros.actions.Node(package, executable, ros_arguments=...)` with
no `name`, `parameters` or `remappings`: launch_ros then runs exactly
`<prefix>/lib/<package>/<executable> --ros-args <ros_arguments> --ros-args` (the trailing,
empty `--ros-args` is where it would have put those), i.e. run_graph's argv. A required
process's exit shuts the launch down (`on_exit=Shutdown`); SIGINT -> SIGTERM -> SIGKILL
use the same timeouts as run_graph. launch and launch_ros are imported only inside the
functions that ros2 launch calls, so the rest is importable (and tested) where they are
not installed.
"""

from __future__ import annotations

from dataclasses import dataclass

from curtainbot_bringup.commands import PROCESS_ENVIRONMENT, SIGINT_TIMEOUT, SIGTERM_TIMEOUT, build_commands
from curtainbot_bringup.graph import Graph, build_graph


@dataclass(frozen=True)
class LaunchNode:
    """The keyword arguments of one launch_ros Node, and whether its exit ends the launch."""

    name: str
    kwargs: dict
    required: bool


def launch_nodes(graph: Graph) -> list[LaunchNode]:
    return [
        LaunchNode(
            name=command.name,
            kwargs={
                "package": command.package,
                "executable": command.executable,
                "exec_name": command.name,  # the output prefix, as run_graph's
                "ros_arguments": list(command.ros_arguments),
                "additional_env": dict(PROCESS_ENVIRONMENT),
                "output": "screen",
                "sigterm_timeout": str(SIGINT_TIMEOUT),
                "sigkill_timeout": str(SIGTERM_TIMEOUT),
            },
            required=command.required,
        )
        for command in build_commands(graph)
    ]


def generate_graph_launch_description(graph_name: str):
    """The LaunchDescription of graph `graph_name`, with its launch arguments:
    record:=DIR (add the bag recorder) and set:='NODE.PARAM=VALUE ...' (overrides)."""
    from launch import LaunchDescription
    from launch.actions import DeclareLaunchArgument, OpaqueFunction

    return LaunchDescription(
        [
            DeclareLaunchArgument("record", default_value="", description="add the bag recorder, writing to DIR"),
            DeclareLaunchArgument(
                "set", default_value="", description="NODE.PARAM=VALUE overrides, space-separated: planner.rate=50.0"
            ),
            OpaqueFunction(function=_node_actions, args=[graph_name]),
        ]
    )


def _node_actions(context, graph_name: str) -> list:
    from launch.actions import Shutdown
    from launch.substitutions import LaunchConfiguration
    from launch_ros.actions import Node

    record = LaunchConfiguration("record").perform(context)
    overrides = LaunchConfiguration("set").perform(context).split()
    graph = build_graph(graph_name, record=record or None, overrides=overrides)
    return [
        Node(
            **node.kwargs,
            on_exit=Shutdown(reason=f"required process {node.name} exited") if node.required else None,
        )
        for node in launch_nodes(graph)
    ]
