"""Shared fixtures of the planner tests: configs, the planner, a C2 checker, a ROS context."""

from __future__ import annotations

import itertools
from collections.abc import Callable

import numpy as np
import pinocchio as pin
import pytest

from curtainbot_model.config import RobotConfig, default_config_path, load_robot_config
from curtainbot_planner.motion_planner import MotionPlanner
from curtainbot_planner.planner_config import PlannerConfig
from curtainbot_planner.target_sampling import PlanSample, WholeBodyPlan, sample_times


@pytest.fixture(scope="session")
def robot() -> RobotConfig:
    return load_robot_config(default_config_path())


@pytest.fixture(scope="session")
def planner(robot: RobotConfig) -> MotionPlanner:
    return MotionPlanner(robot, PlannerConfig())


def _local_max(values: np.ndarray) -> np.ndarray:
    """Per interval k (between samples k and k+1): max |values| over intervals k-1..k+1."""
    magnitude = np.abs(values)
    padded = np.concatenate([magnitude[:1], magnitude, magnitude[-1:]])
    return np.maximum(np.maximum(padded[:-2], padded[1:-1]), padded[2:])


def check_series(name: str, dt: float, increments: np.ndarray, v: np.ndarray, a: np.ndarray) -> None:
    """`increments` (of a position or an orientation) integrate v, v integrates a, and a
    has no step.

    On a C2 signal the trapezoid rule errs by about dt^3 / 12 times the third derivative
    (and by at most dt^2 / 8 times a jump of the jerk, where two quintics meet); these
    derivatives are estimated locally from finite differences of a. A step of the position
    or of the velocity breaks the first two tests; a step of the acceleration makes one
    increment of a stand out from its neighbours, which a jump of the jerk (allowed in C2)
    never does.
    """
    jerk = np.diff(a, axis=0) / dt
    snap = np.diff(a, n=2, axis=0) / dt**2
    snap = np.concatenate([snap[:1], snap], axis=0) if len(snap) else np.zeros_like(jerk)
    p_tolerance = dt**3 / 6.0 * _local_max(jerk) + 1e-9
    v_tolerance = dt**3 / 2.0 * _local_max(snap) + 1e-9
    p_gap = np.abs(increments - dt * (v[1:] + v[:-1]) / 2.0)
    v_gap = np.abs(np.diff(v, axis=0) - dt * (a[1:] + a[:-1]) / 2.0)
    k, axis = np.unravel_index(np.argmax(p_gap - p_tolerance), p_gap.shape)
    assert p_gap[k, axis] <= p_tolerance[k, axis], (
        f"{name}: position does not integrate its velocity at sample {k} (gap {p_gap[k, axis]:.2e})"
    )
    k, axis = np.unravel_index(np.argmax(v_gap - v_tolerance), v_gap.shape)
    assert v_gap[k, axis] <= v_tolerance[k, axis], (
        f"{name}: velocity does not integrate its acceleration at sample {k} (gap {v_gap[k, axis]:.2e})"
    )
    step = np.abs(np.diff(a, axis=0))
    padded = np.concatenate([np.zeros_like(step[:1]), step, np.zeros_like(step[:1])])
    neighbours = np.maximum(padded[:-2], padded[2:])
    excess = step - (1.5 * neighbours + 1e-6)
    k, axis = np.unravel_index(np.argmax(excess), excess.shape)
    assert excess[k, axis] <= 0.0, f"{name}: acceleration steps by {step[k, axis]:.2e} at sample {k}"


def _stack(states: list, key: str) -> np.ndarray:
    return np.array([getattr(s, key) for s in states])


def check_c2(samples: list[PlanSample]) -> None:
    """Every target of consecutive, evenly spaced samples is continuous up to acceleration."""
    t = np.array([s.t for s in samples])
    dt = float(t[1] - t[0])
    assert np.allclose(np.diff(t), dt)
    for name, states in (("trunk", [s.trunk for s in samples]), ("ee_link", [s.end_effector for s in samples])):
        position = _stack(states, "position")
        check_series(name, dt, np.diff(position, axis=0), _stack(states, "velocity"), _stack(states, "acceleration"))
        rotations = [s.rotation for s in states]
        increments = np.array([pin.log3(r1 @ r0.T) for r0, r1 in itertools.pairwise(rotations)])
        check_series(
            f"{name} orientation",
            dt,
            increments,
            _stack(states, "angular_velocity"),
            _stack(states, "angular_acceleration"),
        )
    for leg in range(6):
        feet = [s.feet[leg] for s in samples]
        position = _stack(feet, "position")
        check_series(
            f"leg{leg + 1}_foot", dt, np.diff(position, axis=0), _stack(feet, "velocity"), _stack(feet, "acceleration")
        )


@pytest.fixture
def assert_c2() -> Callable[[list[PlanSample]], None]:
    return check_c2


@pytest.fixture
def c2_series_checker() -> Callable[..., None]:
    return check_series


@pytest.fixture
def sample_plan() -> Callable[..., list[PlanSample]]:
    def sample(plan: WholeBodyPlan, rate: float = 100.0, t_extra: float = 0.5) -> list[PlanSample]:
        return [plan.sample(float(t)) for t in sample_times(plan.t0 - t_extra, plan.t_end + t_extra, rate)]

    return sample
