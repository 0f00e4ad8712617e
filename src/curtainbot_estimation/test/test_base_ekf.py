"""The base EKF against first principles: its Jacobians against finite differences of its own
nominal models, and its estimates on synthetic runs whose truth is known (a static machine with
biased sensors, a constant velocity, a pure yaw turn, a slipping foot, feet changing contact)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from curtainbot_estimation.base_ekf import BASE_DIM, GRAVITY, BaseEkf, EkfNoise

pytestmark = pytest.mark.timeout(60)

# Six feet under a 1.6 m x 1.0 m chassis standing 0.9 m high, in the base frame at start.
FEET = np.array([[x, y, -0.9] for x in (0.8, 0.0, -0.8) for y in (0.5, -0.5)])
RATE = 200.0  # [Hz] IMU and kinematics in these runs
FOOT_NOISE = 1.0e-3  # [m] per axis, the kinematics' noise in these runs


def rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    return pin.rpy.rpyToMatrix(roll, pitch, yaw)


@dataclass
class Truth:
    rotation: Callable[[float], np.ndarray]  # t -> R (odom <- base)
    position: Callable[[float], np.ndarray]
    omega: Callable[[float], np.ndarray]  # [rad/s] base axes
    acceleration: Callable[[float], np.ndarray]  # [m/s^2] odom
    gyro_bias: np.ndarray
    accel_bias: np.ndarray


def run(
    ekf: BaseEkf,
    truth: Truth,
    duration: float,
    seed: int = 0,
    feet_world: Callable[[float], np.ndarray] | None = None,
    contact: Callable[[float], np.ndarray] | None = None,
    imu_noise: tuple[float, float] = (1.0e-4, 1.0e-3),
) -> list:
    """Feed `ekf` IMU samples and kinematic feet measured from `truth`; the updates' results."""
    rng = np.random.default_rng(seed)
    dt = 1.0 / RATE
    world = feet_world or (lambda t: truth.position(0.0) + FEET @ truth.rotation(0.0).T)
    stance = contact or (lambda t: np.ones(len(FEET), dtype=bool))
    updates = []
    for k in range(round(duration * RATE)):
        t = k * dt
        r = truth.rotation(t)
        gyro = truth.omega(t) + truth.gyro_bias + rng.normal(0.0, imu_noise[0] * np.sqrt(RATE), 3)
        accel = r.T @ (truth.acceleration(t) - GRAVITY) + truth.accel_bias
        accel = accel + rng.normal(0.0, imu_noise[1] * np.sqrt(RATE), 3)
        if k > 0:
            ekf.propagate(gyro, accel, dt)
        feet = (world(t) - truth.position(t)) @ r + rng.normal(0.0, FOOT_NOISE, (len(FEET), 3))
        updates.append(ekf.update_feet(feet, np.tile(FOOT_NOISE**2 * np.eye(3), (len(FEET), 1, 1)), stance(t)))
    return updates


def static_truth(rotation: np.ndarray, gyro_bias=(0.0, 0.0, 0.0), accel_bias=(0.0, 0.0, 0.0)) -> Truth:
    return Truth(
        rotation=lambda t: rotation,
        position=lambda t: np.zeros(3),
        omega=lambda t: np.zeros(3),
        acceleration=lambda t: np.zeros(3),
        gyro_bias=np.array(gyro_bias),
        accel_bias=np.array(accel_bias),
    )


def new_ekf(rotation: np.ndarray, position=None, velocity=None, **noise) -> BaseEkf:
    ekf = BaseEkf(EkfNoise(**noise), len(FEET))
    ekf.initialize(rotation, np.zeros(3) if position is None else position, velocity)
    return ekf


def heading_error(estimate: np.ndarray, truth: np.ndarray) -> float:
    return float(np.linalg.norm(pin.log3(truth.T @ estimate)))


def _random_ekf(seed: int) -> BaseEkf:
    rng = np.random.default_rng(seed)
    ekf = new_ekf(pin.exp3(rng.normal(0.0, 0.5, 3)), rng.normal(0.0, 1.0, 3), rng.normal(0.0, 0.1, 3))
    ekf.gyro_bias, ekf.accel_bias = rng.normal(0.0, 1e-3, 3), rng.normal(0.0, 1e-2, 3)
    ekf.feet = rng.normal(0.0, 1.0, (len(FEET), 3))
    ekf.in_contact[:] = True
    return ekf


def _perturbed(ekf: BaseEkf, dx: np.ndarray) -> BaseEkf:
    other = _random_ekf(0)
    other.rotation = ekf.rotation @ pin.exp3(dx[0:3])
    other.position, other.velocity = ekf.position + dx[3:6], ekf.velocity + dx[6:9]
    other.gyro_bias, other.accel_bias = ekf.gyro_bias + dx[9:12], ekf.accel_bias + dx[12:15]
    other.feet = ekf.feet + dx[BASE_DIM:].reshape(-1, 3)
    return other


def _difference(a: BaseEkf, b: BaseEkf) -> np.ndarray:
    """b minus a in the error state's coordinates."""
    return np.concatenate(
        [
            pin.log3(a.rotation.T @ b.rotation),
            b.position - a.position,
            b.velocity - a.velocity,
            b.gyro_bias - a.gyro_bias,
            b.accel_bias - a.accel_bias,
            (b.feet - a.feet).reshape(-1),
        ]
    )


def _numeric_jacobian(ekf: BaseEkf, h: Callable[[BaseEkf], np.ndarray], eps: float = 1e-6) -> np.ndarray:
    """d h / d(error state) by central differences of the perturbed nominal state."""
    columns = []
    for j in range(ekf.dim):
        dx = np.zeros(ekf.dim)
        dx[j] = eps
        columns.append((h(_perturbed(ekf, dx)) - h(_perturbed(ekf, -dx))) / (2 * eps))
    return np.stack(columns, axis=1)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), dt=st.floats(1e-3, 2e-2))
def test_the_transition_is_the_nominal_models_derivative(seed: int, dt: float) -> None:
    ekf = _random_ekf(seed)
    rng = np.random.default_rng(seed + 1)
    gyro, accel = rng.normal(0.0, 0.5, 3), rng.normal(0.0, 5.0, 3) + np.array([0.0, 0.0, 9.81])
    phi = ekf.transition(gyro - ekf.gyro_bias, accel - ekf.accel_bias, dt)
    nominal = _perturbed(ekf, np.zeros(ekf.dim))
    nominal.propagate(gyro, accel, dt)
    eps = 1e-6
    numeric = np.zeros((ekf.dim, ekf.dim))
    for j in range(ekf.dim):
        dx = np.zeros(ekf.dim)
        dx[j] = eps
        plus, minus = _perturbed(ekf, dx), _perturbed(ekf, -dx)
        plus.propagate(gyro, accel, dt)
        minus.propagate(gyro, accel, dt)
        numeric[:, j] = (_difference(nominal, plus) - _difference(nominal, minus)) / (2 * eps)
    np.testing.assert_allclose(phi, numeric, atol=1e-6)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), foot=st.integers(0, 5))
def test_the_measurement_jacobian_is_the_kinematics_derivative(seed: int, foot: int) -> None:
    ekf = _random_ekf(seed)

    def h(state: BaseEkf) -> np.ndarray:
        return state.rotation.T @ (state.feet[foot] - state.position)

    numeric = _numeric_jacobian(ekf, h)
    np.testing.assert_allclose(ekf.measurement_jacobian(foot), numeric, atol=1e-8)


def test_a_static_machine_learns_its_gyro_bias_and_stays_put() -> None:
    """Standing still, the gyro's mean is its bias: the filter's estimate converges to it (the
    independent reference), and position and velocity stay at zero."""
    rotation = rpy(0.01, -0.02, 0.3)
    gyro_bias = np.array([3e-4, -2e-4, 1.5e-4])  # [rad/s] 40-60 deg/h
    truth = static_truth(rotation, gyro_bias, accel_bias=(0.01, -0.008, 0.015))
    ekf = new_ekf(rotation @ rpy(0.002, -0.002, 0.0))  # levelled from a biased accelerometer
    run(ekf, truth, 30.0)
    np.testing.assert_allclose(ekf.gyro_bias, gyro_bias, atol=2e-5)
    assert np.linalg.norm(ekf.position) < 2e-3 and np.linalg.norm(ekf.velocity) < 1e-3
    assert abs(ekf.accel_bias[2] - 0.015) < 3e-3, "the vertical accelerometer bias is observable"
    sigma = np.sqrt(np.diag(ekf.covariance))
    assert np.all(sigma[9:12] < 1e-4), "and the filter knows it"


def test_a_constant_velocity_is_tracked() -> None:
    velocity = np.array([0.05, -0.02, 0.0])  # [m/s] walking speed
    rotation = rpy(0.0, 0.0, 0.4)
    truth = Truth(
        rotation=lambda t: rotation,
        position=lambda t: velocity * t,
        omega=lambda t: np.zeros(3),
        acceleration=lambda t: np.zeros(3),
        gyro_bias=np.zeros(3),
        accel_bias=np.zeros(3),
    )
    ekf = new_ekf(rotation)  # starts believing it stands still
    run(ekf, truth, 4.0)
    np.testing.assert_allclose(ekf.velocity, velocity, atol=2e-3)
    np.testing.assert_allclose(ekf.position, velocity * 4.0, atol=3e-3)


def test_a_pure_yaw_turn_keeps_the_heading() -> None:
    rate = 0.2  # [rad/s] about the base's z axis, 1 rad in 5 s
    start = rpy(0.01, 0.0, 0.0)
    truth = Truth(
        rotation=lambda t: start @ rpy(0.0, 0.0, rate * t),
        position=lambda t: np.zeros(3),
        omega=lambda t: np.array([0.0, 0.0, rate]),
        acceleration=lambda t: np.zeros(3),
        gyro_bias=np.array([0.0, 0.0, 2e-4]),
        accel_bias=np.zeros(3),
    )
    ekf = new_ekf(start)
    run(ekf, truth, 5.0)
    assert np.degrees(heading_error(ekf.rotation, truth.rotation(5.0 - 1.0 / RATE))) < 0.05
    assert np.linalg.norm(ekf.position) < 2e-3


def test_a_slipping_foot_is_rejected_and_re_anchored() -> None:
    rotation = rpy(0.0, 0.0, 0.0)
    truth = static_truth(rotation)
    anchored = truth.position(0.0) + FEET @ rotation.T
    slip = np.zeros_like(anchored)
    slip[2] = [0.04, 0.0, 0.0]  # leg 2's foot slides 40 mm at 1 s

    def feet_world(t: float) -> np.ndarray:
        return anchored + (slip if t >= 1.0 else 0.0)

    ekf = new_ekf(rotation)
    updates = run(ekf, truth, 2.0, feet_world=feet_world)
    slipped = [k for k, u in enumerate(updates) if u.rejected.any()]
    assert slipped == [round(1.0 * RATE)], "rejected once, at the slip"
    assert list(np.flatnonzero(updates[slipped[0]].rejected)) == [2]
    assert np.linalg.norm(ekf.position) < 2e-3, "the base did not follow the slipping foot"
    np.testing.assert_allclose(ekf.feet[2], anchored[2] + slip[2], atol=3e-3)
    assert not any(u.rejected.any() for u in updates[slipped[0] + 1 :]), "re-anchored where it stands"


def test_feet_changing_contact_keep_the_estimate_and_the_covariance_positive() -> None:
    """A tripod gait's contact pattern while the base stands: each foot leaves and re-enters the
    filter every 0.5 s; the covariance stays symmetric positive definite."""
    rotation = rpy(0.0, 0.01, -0.2)
    truth = static_truth(rotation, gyro_bias=(1e-4, 1e-4, -1e-4))
    tripods = np.array([True, False, False, True, True, False])  # front-left, middle-right, rear-left

    def contact(t: float) -> np.ndarray:
        phase = int(t / 0.5) % 3
        return np.ones(6, dtype=bool) if phase == 0 else (tripods if phase == 1 else ~tripods)

    ekf = new_ekf(rotation)
    run(ekf, truth, 6.0, contact=contact)
    assert np.linalg.norm(ekf.position) < 3e-3 and heading_error(ekf.rotation, rotation) < 1e-3
    np.testing.assert_allclose(ekf.covariance, ekf.covariance.T, atol=1e-15)
    assert np.linalg.eigvalsh(ekf.covariance[:BASE_DIM, :BASE_DIM]).min() > 0.0


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), age=st.floats(0.0, 0.3))
def test_the_fix_jacobian_is_the_delayed_prisms_derivative(seed: int, age: float) -> None:
    ekf = _random_ekf(seed)
    ekf.angular_velocity = np.random.default_rng(seed + 2).normal(0.0, 0.2, 3)
    lever = np.array([0.1, -0.05, 0.7])
    _, jacobian = ekf.fix_jacobian(lever, age)

    def h(state: BaseEkf) -> np.ndarray:  # the prism as it was: the state carried back at its rates
        return state.position - state.velocity * age + state.rotation @ pin.exp3(-ekf.angular_velocity * age) @ lever

    numeric = _numeric_jacobian(ekf, h)
    np.testing.assert_allclose(jacobian, numeric, atol=1e-8)


PRISM = np.array([0.0, 0.0, 0.7])


def _walk_with_fixes(latency: float, compensate: bool, outlier_at: float | None = None):
    """Walking at 0.1 m/s from a drifted start (2 cm off, as after a long walk): feet at 200 Hz,
    the prism fixed at 10 Hz and delivered `latency` late (with its age, or as if fresh)."""
    velocity = np.array([0.1, 0.0, 0.0])
    rotation = rpy(0.0, 0.0, 0.3)
    ekf = new_ekf(rotation, position=np.array([0.02, -0.015, 0.0]), velocity=velocity)
    ekf.covariance[3:6, 3:6] = 0.03**2 * np.eye(3)  # and knowing it, as the walk's foot creep has grown it
    rng = np.random.default_rng(5)
    world = FEET @ rotation.T
    used = []
    dt = 1.0 / RATE
    for k in range(round(6.0 * RATE)):
        t = k * dt
        if k > 0:
            ekf.propagate(np.zeros(3), rotation.T @ -GRAVITY, dt)
        feet = (world - velocity * t) @ rotation + rng.normal(0.0, FOOT_NOISE, (len(FEET), 3))
        ekf.update_feet(feet, np.tile(FOOT_NOISE**2 * np.eye(3), (len(FEET), 1, 1)), np.ones(len(FEET), dtype=bool))
        if k % 20 == 0 and t >= latency:
            measured = velocity * (t - latency) + rotation @ PRISM + rng.normal(0.0, 0.002, 3)
            if outlier_at is not None and abs(t - outlier_at) < 1e-9:
                measured = measured + np.array([0.05, 0.0, 0.0])
            used.append(ekf.update_fix(measured, PRISM, latency if compensate else 0.0)[1])
    return ekf, velocity * 6.0 - velocity * dt, used


def test_late_fixes_carried_back_by_their_age_correct_a_drifted_estimate() -> None:
    ekf, truth, used = _walk_with_fixes(0.1, compensate=True)
    assert all(used)
    assert np.linalg.norm(ekf.position - truth) < 1.5e-3
    uncompensated, _, _ = _walk_with_fixes(0.1, compensate=False)
    lag = np.linalg.norm(uncompensated.position - truth)
    assert lag > 5e-3, "taken as fresh, each fix pulls the estimate 0.1 s x 0.1 m/s back"


def test_an_outlying_fix_is_not_used() -> None:
    ekf, truth, used = _walk_with_fixes(0.1, compensate=True, outlier_at=4.0)
    assert used.count(False) == 1 and np.linalg.norm(ekf.position - truth) < 1.5e-3
