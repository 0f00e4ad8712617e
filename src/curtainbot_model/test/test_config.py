"""config/robot.yaml: names, counts, the paper's numbers, and validation of bad input."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from curtainbot_model.config import RobotConfig, default_config_path, parse_robot_config
from curtainbot_model.exceptions import ConfigError


def _raw() -> dict:
    return yaml.safe_load(Path(default_config_path()).read_text())


def test_names_follow_the_design(config: RobotConfig) -> None:
    expected_joints = [f"leg{i}_{k}" for i in range(1, 7) for k in ("coxa", "femur", "tibia")]
    expected_joints += ["arm_1", "arm_2", "arm_3", "manip_1", "manip_2", "manip_3"]
    assert list(config.joint_names) == expected_joints
    assert len(config.cylinders) == 30 and len(set(config.cylinder_names)) == 30
    per_joint = {name: [c for c in config.cylinders if c.joint == name] for name in config.joint_names}
    assert all(len(per_joint[name]) == 1 for name in expected_joints[:21])
    assert all(sorted(c.role for c in per_joint[f"manip_{m}"]) == ["kl", "p", "q"] for m in (1, 2, 3))


def test_paper_numbers(config: RobotConfig) -> None:
    arm = {j.name: j for j in config.joints if not j.name.startswith("leg")}
    # arm_2 pivot to ee_link, stretched: the paper's 2.3 m folding serial-parallel manipulator.
    chain_after_arm_2 = [arm[n].origin_xyz for n in ("arm_3", "manip_1", "manip_2", "manip_3")]
    length = sum(float(np.linalg.norm(x)) for x in chain_after_arm_2) + float(
        np.linalg.norm(config.fixed_frames[-1][2])
    )
    assert length == pytest.approx(2.3, abs=1e-9)
    assert config.payload_max_mass == 100.0
    # Leg 1 front-right, then counter-clockwise seen from above.
    azimuths = [math.atan2(leg.mount_xyz[1], leg.mount_xyz[0]) for leg in config.legs]
    assert azimuths[0] < 0 < azimuths[1]
    assert np.all(np.diff(np.unwrap(azimuths)) > 0)


def test_leg_limits_match_the_joint_specs(config: RobotConfig) -> None:
    for leg in config.legs:
        for name, lower, upper in zip(leg.joint_names, leg.lower, leg.upper):
            assert (config.joint(name).lower, config.joint(name).upper) == (lower, upper)


def test_force_limits_from_pressure_and_areas(config: RobotConfig) -> None:
    spec = config.cylinders[0]
    cap = math.pi * spec.bore_diameter**2 / 4
    annulus = cap - math.pi * spec.rod_diameter**2 / 4
    assert spec.max_push_force == pytest.approx(spec.supply_pressure * cap - spec.return_pressure * annulus)
    assert spec.max_pull_force == pytest.approx(spec.supply_pressure * annulus - spec.return_pressure * cap)


def test_a_joint_limit_beyond_the_stroke_is_rejected() -> None:
    raw = _raw()
    raw["legs"]["joints"]["femur"]["upper"] = 1.3
    with pytest.raises(ConfigError, match=r"leg1_femur_cyl.*outside the stroke"):
        parse_robot_config(raw, Path("bad.yaml"))


def test_a_stroke_too_short_is_rejected() -> None:
    raw = _raw()
    raw["cylinders"]["arm"]["arm_2"]["stroke"] = 0.30
    with pytest.raises(ConfigError, match="arm_2_cyl"):
        parse_robot_config(raw, Path("bad.yaml"))


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        (("legs", "femur_length"), float("nan"), "legs.femur_length"),
        (("legs", "femur_length"), -0.7, "legs.femur_length"),
        (("base", "size"), [1.0, 2.0], "base.size"),
        (("cylinders", "leg", "tibia", "rod_diameter"), 0.09, "rod_diameter"),
        (("legs", "joints", "coxa", "lower"), 0.7, "lower limit"),
        (("schema_version",), 2, "schema_version"),
    ],
)
def test_malformed_values_name_the_key(path: tuple, value: object, message: str) -> None:
    raw = copy.deepcopy(_raw())
    node = raw
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    with pytest.raises(ConfigError, match=message):
        parse_robot_config(raw, Path("bad.yaml"))


def test_a_missing_key_is_named() -> None:
    raw = _raw()
    del raw["cylinders"]["manip_module"]["q"]
    with pytest.raises(ConfigError, match=r"missing key 'q'"):
        parse_robot_config(raw, Path("bad.yaml"))
