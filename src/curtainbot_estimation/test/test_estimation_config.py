"""config/estimation.yaml parsed: every key reaches its field, and a bad key or value is refused
with its name."""

from __future__ import annotations

import copy

import pytest
import yaml

from curtainbot_estimation.estimation_config import EstimationConfigError, parse_estimation_config
from curtainbot_estimation.estimator_node import default_estimation_config_path

RAW = yaml.safe_load(default_estimation_config_path().read_text())


def test_every_key_of_the_file_reaches_the_config() -> None:
    config = parse_estimation_config(RAW)
    for section, target in (("noise", config.noise), ("contact", config.contact), ("estimator", config)):
        for key, value in RAW[section].items():
            expected = tuple(value) if isinstance(value, list) else float(value)  # YAML reads 6.45e5 as text
            assert getattr(target, key) == pytest.approx(expected), f"{section}.{key}"


@pytest.mark.parametrize(
    ("section", "key", "value", "message"),
    [
        ("noise", "foot_wlak", 1e-3, r"noise: unknown keys \['foot_wlak'\]"),
        ("estimator", "measure_load", "heavy", r"estimator.measure_load: not a number"),
        ("estimator", "measure_load", -1.0, "measure_load must be >= 0"),
        ("estimator", "ground_stiffness", 0.0, "ground_stiffness must be > 0"),
        ("estimator", "imu_rpy", [0.0, 0.0], "expected 3 numbers"),
        ("estimator", "max_tilt_sigma", 0.005, "initial_tilt .* must be below max_tilt_sigma"),
        ("contact", "stance_on", 2000.0, "stance_on <= swing_on"),
    ],
)
def test_a_bad_key_or_value_is_refused_with_its_name(section, key, value, message) -> None:
    raw = copy.deepcopy(RAW)
    raw[section][key] = value
    with pytest.raises(EstimationConfigError, match=message):
        parse_estimation_config(raw)
