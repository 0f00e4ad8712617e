"""The model core is plain Python: importing it pulls in no ROS client library."""

from __future__ import annotations

import subprocess
import sys


def test_importing_the_core_imports_no_rclpy() -> None:
    code = (
        "import sys, curtainbot_model, curtainbot_model.urdf_generator;"
        "bad = [m for m in ('rclpy', 'rcl_interfaces', 'can') if m in sys.modules];"
        "print(bad); sys.exit(1 if bad else 0)"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stdout + result.stderr
