"""The driver's parameters: the YAML names only real parameters and merges over the defaults."""

from __future__ import annotations

import pytest
import yaml

from curtainbot_hydraulics.can_database import default_driver_config_path
from curtainbot_hydraulics.driver_config import DriverConfig, merge_driver_config, parameter_names
from curtainbot_hydraulics.exceptions import HydraulicsConfigError


def test_yaml_merges_over_the_defaults_and_matches_them() -> None:
    raw = yaml.safe_load(default_driver_config_path().read_text())["hydraulics_driver"]["ros__parameters"]
    assert set(raw) == set(parameter_names())
    merged = merge_driver_config(raw)
    assert merged == DriverConfig()  # the file documents the defaults
    assert merged.effective_command_timeout == pytest.approx(3 / 200.0)


def test_overrides_apply_and_are_validated() -> None:
    config = merge_driver_config({"setpoint_rate": 100, "fd": True, "channels": ["can0", "can1", "can2"]})
    assert config.setpoint_rate == 100.0 and config.fd and config.channels == ("can0", "can1", "can2")
    assert config.effective_command_timeout == pytest.approx(0.03)
    for bad, match in (
        ({"setpoint_rate": -1.0}, "setpoint_rate"),
        ({"setpoint_rate": float("nan")}, "setpoint_rate"),
        ({"layout": "ring"}, "valid layouts"),
        ({"fd": "yes"}, "fd"),
        ({"bitrate": 1.5}, "bitrate"),
        ({"heartbeat_timeout": 0.01}, "heartbeat_timeout"),
        ({"force_mode": "TORQUE"}, "valid"),
        ({"speed": 3}, "unknown driver parameters"),
    ):
        with pytest.raises(HydraulicsConfigError, match=match):
            merge_driver_config(bad)
