"""The docking correction against a simulated suction prism: the model's ee_link moves on a
known path, the "real" prism sits a known error away from the model's, and fixes arrive
late, noisy and now and then off by a reflection."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from curtainbot_planner.docking_correction import DockingCorrection, DockingCorrectionConfig

DT = 0.01  # [s] the planner's tick
FIX_PERIOD = 0.1  # [s] 10 Hz
PRISM = np.array([-0.1, 0.0, 0.2])


def ee_pose(t: float, velocity: np.ndarray, yaw_rate: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    c, s = np.cos(yaw_rate * t), np.sin(yaw_rate * t)
    rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return np.array([1.2, 0.0, 3.0]) + velocity * t, rotation


def run(
    error: np.ndarray | Callable[[float], np.ndarray],
    duration: float,
    velocity: np.ndarray | None = None,
    yaw_rate: float = 0.0,
    noise: float = 0.0,
    outliers: float = 0.0,
    latency: tuple[float, float] = (0.05, 0.15),
    fixes_until: float = np.inf,
    config: DockingCorrectionConfig | None = None,
    seed: int = 3,
    tilt_std: Callable[[float], float] = lambda t: 0.0,
) -> tuple[DockingCorrection, list[np.ndarray]]:
    """Step the correction as the planner does; the shifts it returned, tick by tick. `error`
    (the real prism from the model's) and the estimate's `tilt_std` [rad] may vary in time."""
    velocity = np.zeros(3) if velocity is None else velocity
    error_at = error if callable(error) else lambda t: error
    rng = np.random.default_rng(seed)
    correction = DockingCorrection(config or DockingCorrectionConfig())
    pending: list[tuple[float, float, np.ndarray]] = []  # (delivery, stamp, measured)
    shifts, next_fix = [], 0.0
    for k in range(round(duration / DT)):
        t = k * DT
        position, rotation = ee_pose(t, velocity, yaw_rate)
        correction.record_model(t, position, rotation, tilt_std(t))
        if t + 1e-9 >= next_fix and t < fixes_until:
            next_fix += FIX_PERIOD
            measured = position + rotation @ PRISM + error_at(t) + noise * rng.standard_normal(3)
            if rng.random() < outliers:
                measured = measured + 0.05 * rng.choice([-1.0, 1.0], 3) / np.sqrt(3.0)
            pending.append((t + rng.uniform(*latency), t, measured))
        for _, stamp, measured in [p for p in pending if p[0] <= t]:
            correction.on_fix(stamp, measured)
        pending = [p for p in pending if p[0] > t]
        shifts.append(correction.update(t, DT, rotation))
    return correction, shifts


def test_a_constant_model_error_is_found_from_late_noisy_fixes_and_applied_smoothly() -> None:
    error = np.array([0.0015, -0.0020, 0.0008])
    correction, shifts = run(error, 8.0, velocity=np.array([0.008, 0.0, 0.0]), noise=0.002)
    assert np.linalg.norm(correction.error - error) < 0.0007  # 30 fixes of 2 mm: ~0.4 mm per axis
    assert np.linalg.norm(shifts[-1] - correction.error) < 1e-9  # caught up
    steps = np.linalg.norm(np.diff(np.array(shifts), axis=0), axis=1)
    assert steps.max() <= correction.config.max_rate * DT * (1 + 1e-9)  # never a step in the target


def test_the_fixes_latency_is_taken_out_on_a_moving_arm() -> None:
    # 0.1 m/s and 50-150 ms latency: matching each fix with the model's newest position instead
    # of its own stamp's would read 5-15 mm of error that is not there.
    correction, _ = run(np.zeros(3), 5.0, velocity=np.array([0.1, 0.05, 0.0]), yaw_rate=0.2)
    assert np.linalg.norm(correction.error) < 1e-4  # interpolation over 10 ms ticks


def test_reflections_do_not_bias_the_error() -> None:
    error = np.array([0.002, 0.0, -0.001])
    correction, _ = run(error, 8.0, noise=0.002, outliers=0.1, seed=5)
    assert np.linalg.norm(correction.error - error) < 0.0008


def test_without_fixes_the_shift_returns_to_zero_at_its_rate() -> None:
    error = np.array([0.003, 0.0, 0.0])
    correction, shifts = run(error, 12.0, fixes_until=6.0)
    at_loss = shifts[round(6.0 / DT)]
    assert np.linalg.norm(at_loss - error) < 1e-6
    assert not correction.error.any() and not shifts[-1].any()  # window (3 s) + 3 mm at 2 mm/s < 6 s
    # The window holds too few fixes from 8 s; 3 mm at 2 mm/s take 1.5 s back to zero.
    returning = np.linalg.norm(shifts[round(8.7 / DT)])
    assert 0.0 < returning < 0.003


def test_an_error_beyond_its_bound_is_refused() -> None:
    correction, shifts = run(np.array([0.0, 0.03, 0.0]), 5.0)
    assert correction.refused and not correction.error.any() and not shifts[-1].any()


def test_a_panel_grasped_before_the_shift_caught_up_is_carried_to_the_mark() -> None:
    """The real suction frame sits `error` from the model's: grasped while only part of it was
    taken out, the panel sits displaced on the cup; from then on the shift puts the panel, not
    the cup, where the model's would be, and the "measured" ee_link says where the panel is."""
    error = np.array([0.0, 0.001, -0.002])
    correction, _ = run(error, 4.0)  # converged
    rotation = ee_pose(0.0, np.zeros(3))[1]
    correction.applied = 0.25 * error  # as at a grasp 0.75 s after the first lock at 2 mm/s
    nominal_panel = np.array([0.5, 0.0, 1.0])  # where the model's ee_link holds it (offset dropped)
    commanded = nominal_panel - correction.applied
    real_cup = commanded + error  # the model's ee_link reaches its command; the real one is `error` off
    correction.grasped(rotation)
    panel = nominal_panel  # the panel stays where it lay: it sits (panel - real_cup) from the cup
    assert np.allclose(rotation @ correction.on_cup, panel - real_cup)
    for _ in range(400):  # the shift settles (no step: it moves at max_rate)
        shift = correction.update(3.99, DT, rotation)  # the run's residuals still in the window
    mark = np.array([1.2, 0.0, 3.4])
    real_cup_at_mark = mark - shift + error  # the model's ee_link commanded to mark - shift
    assert np.allclose(real_cup_at_mark + rotation @ correction.on_cup, mark, atol=1e-9)  # the panel at its mark
    measured = (mark - shift) + correction.error + correction.panel_offset(rotation)
    assert np.allclose(measured, mark, atol=1e-9)  # and the phases see it there
    correction.released()
    assert not correction.on_cup.any()


def test_fixes_taken_before_the_estimates_tilt_settled_are_not_kept() -> None:
    """The estimator's start-up (closed-loop wall_walking): the estimate's tilt is 0.1 deg off
    at first, 2.5 mm at the prism, and settles with its standard deviation; a grasp 3.6 s in
    must see the settled error, not a window's mean that still holds the transient."""
    settled = np.array([0.0, 0.0, -0.0001])
    tilt_std = lambda t: np.radians(0.06 * np.exp(-t / 2.0) + 0.025)  # noqa: E731 (as measured, deg)
    transient = lambda t: settled + np.array([0.0, 0.0, -0.004]) * np.exp(-t / 1.0)  # noqa: E731
    window_config = DockingCorrectionConfig(min_fixes=5)
    gated, _ = run(transient, 3.6, tilt_std=tilt_std, config=window_config)
    ungated, _ = run(transient, 3.6, config=window_config)
    assert np.radians(window_config.max_tilt_std) >= tilt_std(3.6)  # settled by now
    assert np.linalg.norm(gated.error - settled) < 0.0003
    assert np.linalg.norm(ungated.error - settled) > 0.0005  # what the gate removes
    assert gated.tilt_settled
    never, shifts = run(settled, 3.6, tilt_std=lambda t: np.radians(0.1))
    assert never.fixes == 0 and not never.tilt_settled and not shifts[-1].any()


def test_a_fix_outside_the_models_history_is_not_used() -> None:
    correction = DockingCorrection(DockingCorrectionConfig())
    assert not correction.on_fix(0.0, np.zeros(3))  # no model yet
    correction.record_model(1.0, np.zeros(3), np.eye(3))
    correction.record_model(1.01, np.zeros(3), np.eye(3))
    assert not correction.on_fix(0.5, PRISM)  # older than the history
    assert not correction.on_fix(1.02, PRISM)  # newer than the model
    assert correction.on_fix(1.005, PRISM)


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"window": 0.0}, "window must be positive"),
        ({"min_fixes": 0}, "min_fixes must be at least 1"),
        ({"max_tilt_std": -0.1}, "max_tilt_std must be positive"),
        ({"prism": (0.0, float("nan"), 0.0)}, "prism must be 3 finite numbers"),
    ],
)
def test_bad_settings_are_named(changes: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        DockingCorrectionConfig(**changes).validate()


@settings(max_examples=40, deadline=None)
@given(
    error=st.tuples(*[st.floats(-0.015, 0.015)] * 3).map(np.array),
    velocity=st.tuples(*[st.floats(-0.2, 0.2)] * 3).map(np.array),
    yaw_rate=st.floats(-0.3, 0.3),
)
def test_noise_free_fixes_give_the_error_exactly(error: np.ndarray, velocity: np.ndarray, yaw_rate: float) -> None:
    # The path is linear in position but not in rotation: interpolation leaves a small residue.
    correction, _ = run(error, 2.0, velocity=velocity, yaw_rate=yaw_rate)
    if np.linalg.norm(error) <= correction.config.max_correction:
        assert np.linalg.norm(correction.error - error) < 2e-5
    else:
        assert correction.refused
