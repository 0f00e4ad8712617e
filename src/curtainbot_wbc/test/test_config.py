"""wbc.yaml validation and the no-ROS core."""

from __future__ import annotations

import subprocess
import sys

import pytest
import yaml

from curtainbot_wbc.config import default_wbc_config_path, parse_wbc_config
from curtainbot_wbc.exceptions import WbcConfigError


def _raw() -> dict:
    return yaml.safe_load(default_wbc_config_path().read_text())


def test_default_levels_follow_the_issue(wbc_config) -> None:
    assert wbc_config.levels == (("end_effector",), ("trunk", "swing_feet"), ("posture", "torque", "contact_forces"))
    assert wbc_config.rate == 500.0 and wbc_config.level_of("trunk") == 3


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda r: r.update(levels=[["end_effector"], ["trunk"]]), "exactly once"),
        (
            lambda r: r.update(levels=[["end_effector", "trunk", "swing_feet", "posture", "torque", "nope"]]),
            "exactly once",
        ),
        (lambda r: r.update(backend="cplex"), "backend"),
        (lambda r: r.update(rate=-1), "rate"),
        (lambda r: r["tasks"]["trunk"].update(kp=[-1.0] * 6), "gains"),
        (lambda r: r.update(normal_force_min=2e4), "normal_force_min"),
    ],
)
def test_bad_config_is_rejected(change, message: str) -> None:
    raw = _raw()
    change(raw)
    with pytest.raises(WbcConfigError, match=message):
        parse_wbc_config(raw)


def test_core_imports_no_ros() -> None:
    code = (
        "import sys, curtainbot_wbc.controller;"
        "bad = [m for m in ('rclpy',) if m in sys.modules]; print(bad); sys.exit(1 if bad else 0)"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stdout + result.stderr
