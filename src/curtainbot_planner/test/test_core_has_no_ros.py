"""The planner core is plain Python: importing every core module pulls in no ROS client library."""

from __future__ import annotations

import pkgutil
import subprocess
import sys

import curtainbot_planner

NODE_MODULES = {"planner_node", "conversions"}


def test_importing_the_core_imports_no_rclpy() -> None:
    core = sorted(m.name for m in pkgutil.iter_modules(curtainbot_planner.__path__) if m.name not in NODE_MODULES)
    assert {"gait", "swing_trajectory", "footholds", "plan_validation", "trunk_planner", "turning"} <= set(core)
    imports = ";".join(f"import curtainbot_planner.{name}" for name in core)
    code = (
        f"import sys; {imports};"
        "bad = [m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rcl_interfaces', 'curtainbot_msgs')];"
        "print(bad); sys.exit(1 if bad else 0)"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stdout + result.stderr
