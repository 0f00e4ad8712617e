"""ros2 launch curtainbot_bringup robot.launch.py [record:=DIR] [set:='NODE.PARAM=VALUE ...']

The `robot` graph of curtainbot_bringup.graph; `run_graph robot` starts the same processes with
the same arguments without launch. Nothing else belongs here (a test checks): processes,
files and parameters are added to the graph's description.
"""

from curtainbot_bringup.launch_description import generate_graph_launch_description

GRAPH = "robot"


def generate_launch_description():
    return generate_graph_launch_description(GRAPH)
