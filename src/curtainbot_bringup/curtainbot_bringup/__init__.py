"""CurtainBot bringup: the graphs (`sim`, `robot`) as plain data, built into ros2 launch files
on the robot's PC and into processes by the launch-free runner (`run_graph`) here.

`graph` describes, `commands` resolves a description into command lines, `runner` starts,
watches and stops them; none of these imports rclpy. `launch_description` adapts the same
command lines to launch_ros, `graph_probe` checks a running graph over DDS.
"""
