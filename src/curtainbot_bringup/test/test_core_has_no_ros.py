"""The description, the command lines, the runner and the launch adapter are plain Python:
importing them pulls in no ROS client library and no launch (neither exists where
scenario tests only need a subprocess runner, and launch does not exist here at all)."""

from __future__ import annotations

import pkgutil
import subprocess
import sys

import curtainbot_bringup

ROS_MODULES = {"graph_probe", "operator", "scenario_runner", "estimation_replay"}  # DDS, or the node's messages


def test_importing_the_core_imports_no_rclpy_and_no_launch() -> None:
    core = sorted(m.name for m in pkgutil.iter_modules(curtainbot_bringup.__path__) if m.name not in ROS_MODULES)
    assert {"graph", "commands", "runner", "run_graph", "launch_description", "exceptions"} <= set(core)
    imports = ";".join(f"import curtainbot_bringup.{name}" for name in core)
    code = (
        f"import sys; {imports};"
        "bad = [m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rcl_interfaces', 'launch', 'launch_ros')];"
        "print(bad); sys.exit(1 if bad else 0)"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stdout + result.stderr
