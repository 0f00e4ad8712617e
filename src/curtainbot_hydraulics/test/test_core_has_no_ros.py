"""The cores are plain Python: no rclpy anywhere in them, python-can only behind can_bus.py.

(cantools itself imports python-can for its tester module, so the cores that read the
database load it indirectly; none of our cores uses it.)
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import curtainbot_hydraulics

DATABASE_CORES = (
    "codec",
    "can_database",
    "bus_load",
    "driver_core",
    "simulated_controller",
    "feedback_monitor",
    "setpoint_scheduler",
    "gripper",
    "driver_diagnostics",
)
PLAIN_CORES = (
    "bus_layout",
    "cylinder_mapping",
    "torque_allocation",
    "driver_config",
    "driver_state_machine",
    "faults",
    "episodes",
    "servo_valve_model",
    "protocol",
    "exceptions",
)
BUS_ADAPTERS = {"can_bus.py", "driver_node.py", "simulated_machine.py"}


def _imported(modules: tuple[str, ...]) -> list[str]:
    imports = ";".join(f"import curtainbot_hydraulics.{name}" for name in modules)
    code = f"import sys;{imports};print(','.join(m for m in ('rclpy', 'can') if m in sys.modules))"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    return [m for m in result.stdout.strip().split(",") if m]


def test_no_core_imports_rclpy() -> None:
    assert "rclpy" not in _imported(DATABASE_CORES + PLAIN_CORES)


def test_geometry_and_safety_cores_import_no_python_can() -> None:
    assert _imported(PLAIN_CORES) == []


def test_only_the_bus_adapters_use_python_can() -> None:
    package = Path(curtainbot_hydraulics.__file__).parent
    users = {p.name for p in package.glob("*.py") if re.search(r"^\s*(import can\b|from can\b)", p.read_text(), re.M)}
    assert users <= BUS_ADAPTERS, users
