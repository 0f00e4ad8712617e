"""The YAML parameter file merges over the code defaults and bad values name their key."""

from __future__ import annotations

import pytest

from curtainbot_planner.exceptions import PlannerConfigError, PlannerError
from curtainbot_planner.planner_config import (
    PlannerConfig,
    default_planner_config_path,
    flatten_planner_config,
    load_planner_config,
    planner_config_from_dict,
    unflatten_parameters,
)


def test_installed_parameter_file_equals_the_code_defaults() -> None:
    path = default_planner_config_path()
    assert path.is_file(), path
    assert load_planner_config(path) == PlannerConfig()


def test_partial_override_merges_over_the_defaults() -> None:
    config = planner_config_from_dict(
        {"gait": {"pattern": "wave", "duty_factor": 0.85}, "task": {"phases": {"dock": {"duration": 8.0}}}}
    )
    assert config.gait.pattern == "wave" and config.gait.duty_factor == 0.85
    assert config.gait.cycle_time == PlannerConfig().gait.cycle_time
    assert config.task.phases["dock"].duration == 8.0
    assert config.task.phases["dock"].position_tolerance == PlannerConfig().task.phases["dock"].position_tolerance


def test_flattened_parameters_round_trip() -> None:
    config = planner_config_from_dict({"stability": {"margin": 0.2}})
    flat = flatten_planner_config(config)
    assert flat["stability.margin"] == 0.2 and flat["task.phases.dock.timeout"] == 12.0
    assert planner_config_from_dict(unflatten_parameters(flat)) == config


@pytest.mark.parametrize(
    ("raw", "message"),
    [
        ({"gait": {"pattern": "gallop"}}, "gait.pattern"),
        ({"gait": {"cycle_time": -1.0}}, "gait.cycle_time"),
        ({"gait": {"strides": 0.3}}, "unknown key gait.strides"),
        ({"rate": 0.0}, "rate"),
        ({"task": {"phases": {"dock": {"timeout": 1.0}}}}, "task.phases.dock.timeout"),
        ({"trunk": {"min_height": 0.9}}, "min_height"),
    ],
)
def test_bad_values_name_their_key(raw, message) -> None:
    with pytest.raises(PlannerConfigError, match=message) as error:
        planner_config_from_dict(raw)
    assert isinstance(error.value, PlannerError)
