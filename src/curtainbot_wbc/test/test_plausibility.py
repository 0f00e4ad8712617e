"""Plausibility limits on the core (no DDS): each limit passes a target just inside it and
holds on one just outside, naming the limit; a property test over all of them at once;
the config section agrees with the dataclass's defaults; stamps and frames on the cycle."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from curtainbot_wbc.config import default_wbc_config_path, parse_wbc_config
from curtainbot_wbc.controller import CommandMode
from curtainbot_wbc.exceptions import WbcConfigError
from curtainbot_wbc.plausibility import MOTION_LIMITS, PlausibilityLimits, estimate_violation, stamp_violation

LIMITS = PlausibilityLimits()
TRIPOD_SWING = (1, 3, 5)  # leg2, leg4, leg6 swing (as in conftest)
SWING_LEG = TRIPOD_SWING[0]


def _rotated(rotation: np.ndarray, angle: float, axis=(0.0, 0.0, 1.0)) -> np.ndarray:
    return pin.exp3(angle * np.asarray(axis, dtype=float)) @ rotation


def _ground(controller, state) -> float:
    """The stance feet's ground contacts' mean height, from Pinocchio (the reference)."""
    dyn = controller.dynamics
    dyn.update(*dyn.configuration(state))
    heights = [dyn.frame_placement(f).translation[2] for f in dyn.foot_frames]
    return float(np.mean(heights)) - controller.robot.legs[0].foot_radius


DIRECTION = np.array([0.6, 0.0, 0.8])  # a unit vector off the axes


def _set(targets, limit: str, size: float, ground: float = 0.0, direction: np.ndarray = DIRECTION) -> None:
    """Put the quantity `limit` bounds at `size` (its units) along `direction` (the rotation
    axis for an orientation), the rest unchanged; a height is `size` above `ground`."""
    trunk, ee, foot = targets.trunk, targets.end_effector, targets.feet[SWING_LEG]
    if limit == "end_effector_position":
        ee.position = ee.position + size * direction
    elif limit == "end_effector_orientation":
        ee.rotation = _rotated(ee.rotation, size, direction)
    elif limit == "trunk_position":
        trunk.position = trunk.position + size * direction
    elif limit == "trunk_orientation":
        trunk.rotation = _rotated(trunk.rotation, size, direction)
    elif limit == "swing_foot_position":
        foot.position = foot.position + size * direction
    elif limit in ("trunk_height_min", "trunk_height_max"):
        trunk.position = np.array([trunk.position[0], trunk.position[1], ground + size])
    elif limit.startswith("foot_"):
        setattr(foot, limit.removeprefix("foot_"), size * direction)
    else:  # trunk_linear_velocity, end_effector_angular_acceleration, ...
        target = ee if limit.startswith("end_effector_") else trunk
        setattr(target, limit.removeprefix("end_effector_").removeprefix("trunk_"), size * direction)


DISTANCE_LIMITS = (
    "end_effector_position",
    "end_effector_orientation",
    "trunk_position",
    "trunk_orientation",
    "swing_foot_position",
)
ALL_LIMITS = (*DISTANCE_LIMITS, *(name for name, _, _, _ in MOTION_LIMITS))


@pytest.fixture
def tripod(make_controller, standing_state, rest_targets):
    """A controller on the default limits and targets at rest with three swing feet."""
    controller = make_controller()
    return controller, lambda: rest_targets(controller, standing_state, 0.0, TRIPOD_SWING)


@pytest.mark.parametrize("limit", ALL_LIMITS)
def test_each_limit_passes_inside_and_holds_just_outside(tripod, standing_state, limit: str) -> None:
    controller, targets_at_rest = tripod
    bound = getattr(LIMITS, limit)
    inside = targets_at_rest()
    _set(inside, limit, 0.98 * bound)
    command = controller.step(standing_state, inside)
    assert command.mode == CommandMode.CONTROLLING, command.fallback_reason
    outside = targets_at_rest()
    _set(outside, limit, 1.02 * bound)
    held = controller.step(standing_state, outside)
    assert held.mode == CommandMode.HOLDING and held.fallback_active
    assert held.rejection is not None and held.rejection.limit == limit, held.fallback_reason
    assert limit in held.fallback_reason and f"{1.02 * bound:.4g}" in held.fallback_reason
    assert np.all(held.joint_velocities == 0.0)  # the hold path: the last good posture, still
    np.testing.assert_array_equal(held.joint_positions, command.joint_positions)


@pytest.mark.parametrize(
    ("limit", "inside", "outside"), [("trunk_height_min", 0.02, -0.02), ("trunk_height_max", -0.02, 0.02)]
)
def test_trunk_height_range(make_controller, standing_state, rest_targets, limit, inside, outside) -> None:
    """Height of the trunk target above the stance feet's ground contacts; the distance limit
    is opened here, or it would reject first."""
    open_distance = dataclasses.replace(LIMITS, trunk_position=math.inf)
    controller = make_controller(plausibility=open_distance)
    ground = _ground(controller, standing_state)
    bound = getattr(LIMITS, limit)
    targets = rest_targets(controller, standing_state)
    _set(targets, limit, bound + inside, ground)
    command = controller.step(standing_state, targets)
    assert command.mode != CommandMode.HOLDING, command.fallback_reason
    targets = rest_targets(controller, standing_state)
    _set(targets, limit, bound + outside, ground)
    held = controller.step(standing_state, targets)
    assert held.mode == CommandMode.HOLDING and held.rejection.limit == "trunk_height", held.fallback_reason
    assert held.rejection.value == pytest.approx(bound + outside, abs=1e-9)


def test_the_measured_cases_of_issue_13_are_rejected(tripod, standing_state, make_controller, rest_targets) -> None:
    """ee 0.5 m away, trunk z -0.3 m, a trunk twist of 1e3 m/s, a swing foot 0.5 m up."""
    controller, targets_at_rest = tripod
    up, ahead = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])
    cases = {
        "end_effector_position": lambda t: setattr(t.end_effector, "position", t.end_effector.position + 0.5 * ahead),
        "trunk_height": lambda t: setattr(t.trunk, "position", t.trunk.position * (1.0 - up) - 0.3 * up),
        "trunk_linear_velocity": lambda t: setattr(t.trunk, "linear_velocity", 1e3 * ahead),
        "swing_foot_position": lambda t: setattr(t.feet[SWING_LEG], "position", t.feet[SWING_LEG].position + 0.5 * up),
    }
    for limit, change in cases.items():
        targets = targets_at_rest()
        change(targets)
        held = controller.step(standing_state, targets)
        assert held.mode == CommandMode.HOLDING and held.rejection.limit == limit, held.fallback_reason


ALSO_BROKEN_BY = {"trunk_position": ("trunk_height",)}  # (in-range trunk offsets keep the height in range)
_UNIT = st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3).filter(lambda v: np.linalg.norm(v) > 0.1)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    fractions=st.lists(st.floats(0.0, 0.97), min_size=len(ALL_LIMITS), max_size=len(ALL_LIMITS)),
    directions=st.lists(_UNIT, min_size=len(ALL_LIMITS), max_size=len(ALL_LIMITS)),
    broken=st.one_of(st.none(), st.sampled_from(ALL_LIMITS)),
    excess=st.floats(1.03, 30.0),
)
def test_no_target_inside_the_limits_holds_and_none_outside_is_tracked(
    make_controller, standing_state, rest_targets, fractions, directions, broken, excess
) -> None:
    """Every target quantity at a random fraction of its bound in a random direction: the
    WBC controls; one of them beyond its bound: it holds and names that limit."""
    controller = _property_controller(make_controller)
    targets = rest_targets(controller, standing_state, 0.0, TRIPOD_SWING)
    for limit, fraction, direction in zip(ALL_LIMITS, fractions, directions):
        size = (excess if limit == broken else fraction) * getattr(LIMITS, limit)
        _set(targets, limit, size, direction=np.asarray(direction) / np.linalg.norm(direction))
    command = controller.step(standing_state, targets)
    if broken is None:
        assert command.mode == CommandMode.CONTROLLING, command.fallback_reason
    else:
        assert command.mode == CommandMode.HOLDING, f"{broken} x {excess} was tracked"
        # A trunk target far enough away vertically also leaves the height range: either names it.
        assert command.rejection.limit in {broken, *ALSO_BROKEN_BY.get(broken, ())}, command.fallback_reason


_controllers: dict[str, object] = {}


def _property_controller(make_controller):
    """One controller for every example (construction costs ~0.5 s); its state between
    examples is only the last good command, which no assertion reads."""
    if "default" not in _controllers:
        _controllers["default"] = make_controller()
    return _controllers["default"]


def test_yaml_and_dataclass_defaults_agree() -> None:
    raw = yaml.safe_load(default_wbc_config_path().read_text())
    assert parse_wbc_config(raw).plausibility == PlausibilityLimits()
    assert set(raw["plausibility"]) == {f.name for f in dataclasses.fields(PlausibilityLimits)}


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"trunk_positon": 0.1}, "unknown plausibility keys"),
        ({"trunk_position": -0.1}, "trunk_position must be a positive number"),
        ({"foot_velocity": float("nan")}, "foot_velocity must be a positive number"),
        ({"trunk_height_min": 1.2}, "trunk_height_min must be below"),
        ({"frame_id": ""}, "frame_id must not be empty"),
    ],
)
def test_bad_plausibility_config_is_rejected(change, message) -> None:
    raw = yaml.safe_load(default_wbc_config_path().read_text())
    raw["plausibility"].update(change)
    with pytest.raises(WbcConfigError, match=message):
        parse_wbc_config(raw)


@pytest.mark.parametrize(
    ("age", "limit"),
    [
        (0.099, None),
        (0.101, "stale_timeout"),
        (-0.049, None),
        (-0.051, "max_future_stamp"),
        (-1000.0, "max_future_stamp"),
    ],
)
def test_stamp_age_both_ways(age: float, limit: str | None) -> None:
    rejection = stamp_violation("trunk_target", age, 0.1, 0.05)
    assert (rejection and rejection.limit) == limit


@pytest.mark.parametrize(
    ("variances", "rejected"),
    [
        ((0.0, 0.0, 0.0), False),  # a simulation's truth, or an estimator that gives none
        ((0.049**2, 1e-6, 1e-6), False),
        ((1e-6, 1e-6, 0.051**2), True),  # the largest of the three counts
        ((1e6 + 1e-4, 1e6 + 1e-4, 1e6 + 1e-4), True),  # the estimator's mark of an invalid estimate
        ((float("nan"), 0.0, 0.0), True),
        ((-1.0, 0.0, 0.0), True),  # a negative variance is no covariance
    ],
)
def test_a_base_state_its_covariance_disowns_is_rejected(variances, rejected: bool) -> None:
    covariance = np.zeros(36)
    covariance[[0, 7, 14]] = variances
    rejection = estimate_violation(LIMITS, covariance)
    assert (rejection is not None) == rejected
    if rejected:
        assert (rejection.input, rejection.limit) == ("base_state", "base_position_sigma")
