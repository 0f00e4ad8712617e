"""ImuModel against first principles: with no motion the mean is the turn-on bias, the white
noise's spread and Allan deviation are the configured densities, the bias random walk grows
like sqrt(t), and a seed fixes a run; the imu section of sim.yaml is validated key by key."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from curtainbot_sim.exceptions import SimConfigError
from curtainbot_sim.imu_model import ImuModel
from curtainbot_sim.sim_config import ImuConfig, SimConfig, parse_sim_config

pytestmark = pytest.mark.timeout(60)

RATE = 200.0
ZERO = np.zeros(3)

WHITE_ONLY = {"gyro_bias_instability": 0.0, "accel_bias_instability": 0.0, "gyro_resolution": 0.0}
WHITE_ONLY |= {"accel_resolution": 0.0, "gyro_turn_on_bias": 0.0, "accel_turn_on_bias": 0.0}


def _still(model: ImuModel, n: int) -> tuple[np.ndarray, np.ndarray]:
    """n samples of a motionless IMU: true rate 0, true specific force 0 (gravity left out)."""
    return model.measure_many(np.zeros((n, 3)), np.zeros((n, 3)))


def _allan_deviation(samples: np.ndarray, per_cluster: int) -> np.ndarray:
    """Non-overlapping Allan deviation per axis at tau = per_cluster / rate."""
    clusters = len(samples) // per_cluster
    means = samples[: clusters * per_cluster].reshape(clusters, per_cluster, -1).mean(axis=1)
    return np.sqrt(0.5 * np.mean(np.diff(means, axis=0) ** 2, axis=0))


def test_motionless_mean_is_the_turn_on_bias(sim_config) -> None:
    """The run's mean of each axis converges to its turn-on bias, within 5 standard errors of
    the white noise (quantised). The bias walk is off here: a random walk's time average does
    not converge (its spread grows like sqrt(T)); test_bias_random_walk_grows_like_sqrt_t has it."""
    config = dataclasses.replace(sim_config.imu, gyro_bias_instability=0.0, accel_bias_instability=0.0)
    model = ImuModel(config, seed=5)
    n = 200_000  # 1000 s at 200 Hz
    gyro, accel = _still(model, n)
    tolerance = 5.0 * np.sqrt(model.variances() / n)
    for row, measured in enumerate((gyro, accel)):
        assert np.abs(measured.mean(axis=0) - model.turn_on_bias[row]).max() < tolerance[row]
        # ... and the turn-on bias is what the check sees: far above the tolerance.
        assert np.abs(model.turn_on_bias[row]).max() > 10.0 * tolerance[row]
    assert np.array_equal(model.bias, model.turn_on_bias)


def test_white_noise_sigma_and_allan_deviation_are_the_densities(sim_config) -> None:
    """Per-sample std = density sqrt(rate); Allan deviation N / sqrt(tau) at 0.1 s and 1 s."""
    config = dataclasses.replace(sim_config.imu, **WHITE_ONLY)
    model = ImuModel(config, seed=6)
    n = 200_000
    gyro, accel = _still(model, n)
    for measured, density in ((gyro, config.gyro_noise_density), (accel, config.accel_noise_density)):
        sigma = density * math.sqrt(config.rate)
        # std of a sample std: sigma / sqrt(2 n) (0.16 %); 5 of those
        assert measured.std(axis=0) == pytest.approx(np.full(3, sigma), rel=5.0 / math.sqrt(2 * n))
        for per_cluster in (20, 200):
            tau = per_cluster / config.rate
            clusters = n // per_cluster
            expected = density / math.sqrt(tau)
            assert _allan_deviation(measured, per_cluster) == pytest.approx(
                np.full(3, expected), rel=5.0 / math.sqrt(2 * (clusters - 1))
            )
    gyro_sigma, accel_sigma = model.white_sigma
    assert gyro_sigma == pytest.approx(0.2 * math.pi / 180 / 60 * math.sqrt(RATE), rel=1e-3)  # 0.2 deg/sqrt(h)
    assert accel_sigma == pytest.approx(0.05 / 60 * math.sqrt(RATE), rel=1e-3)  # 0.05 m/s/sqrt(h)


def test_bias_random_walk_grows_like_sqrt_t(sim_config) -> None:
    """Over independent runs the bias's excursion has std instability sqrt(t / bias_time):
    the instability itself at bias_time, half of it at a quarter of that."""
    config = dataclasses.replace(sim_config.imu, **WHITE_ONLY, bias_time=10.0)
    config = dataclasses.replace(config, gyro_noise_density=0.0, accel_noise_density=0.0)
    runs, n = 300, round(10.0 * RATE)
    walks = np.empty((runs, n, 2, 3))
    for run in range(runs):
        gyro, accel = _still(ImuModel(config, seed=1000 + run), n)
        walks[run] = np.stack((gyro, accel), axis=1)
    instability = np.array([config.gyro_bias_instability, config.accel_bias_instability])
    for seconds in (0.625, 2.5, 10.0):
        k = round(seconds * RATE) - 1  # sample k has walked k steps
        spread = np.sqrt(np.mean(walks[:, k] ** 2, axis=(0, 2)))  # RMS over runs and axes (900 values)
        expected = instability * math.sqrt(k / RATE / config.bias_time)
        assert spread == pytest.approx(expected, rel=5.0 / math.sqrt(2 * 3 * runs))
    assert np.all(walks[:, 0] == 0.0)  # the first sample has not walked yet


def test_a_seed_fixes_the_run_and_batches_are_single_samples() -> None:
    config = ImuConfig()
    first, again, other = ImuModel(config, seed=3), ImuModel(config, seed=3), ImuModel(config, seed=4)
    assert np.array_equal(first.turn_on_bias, again.turn_on_bias)
    assert not np.any(first.turn_on_bias == other.turn_on_bias)
    assert np.array_equal(ImuModel(config).turn_on_bias, ImuModel(config, seed=config.seed).turn_on_bias)
    rng = np.random.default_rng(0)
    true_gyro, true_accel = rng.normal(size=(50, 3)), rng.normal(size=(50, 3)) + np.array([0.0, 0.0, 9.81])
    one_by_one = [first.measure(g, a) for g, a in zip(true_gyro, true_accel, strict=True)]
    gyro, accel = again.measure_many(true_gyro, true_accel)
    assert np.array_equal(gyro, np.array([g for g, _ in one_by_one]))
    assert np.array_equal(accel, np.array([a for _, a in one_by_one]))
    assert np.array_equal(first.bias_walk, again.bias_walk)
    assert not np.array_equal(other.measure_many(true_gyro, true_accel)[0], gyro)


def test_quantisation_rounds_to_the_lsb_and_adds_its_variance(sim_config) -> None:
    config = sim_config.imu
    assert config.gyro_resolution > 0.0 and config.accel_resolution > 0.0
    model = ImuModel(config)
    gyro, accel = model.measure_many(np.full((100, 3), 0.1), np.full((100, 3), 9.81))
    for measured, lsb in ((gyro, config.gyro_resolution), (accel, config.accel_resolution)):
        steps = measured / lsb
        assert steps == pytest.approx(np.round(steps), abs=1e-6)
    expected = model.white_sigma**2 + np.array([config.gyro_resolution, config.accel_resolution]) ** 2 / 12.0
    assert model.variances() == pytest.approx(expected, rel=1e-12)
    assert ImuModel(dataclasses.replace(config, **WHITE_ONLY)).variances() == pytest.approx(model.white_sigma**2)


def test_sim_yaml_imu_section_is_the_defaults(sim_config) -> None:
    """One source of truth for the numbers: the dataclass's defaults are config/sim.yaml's."""
    assert sim_config.imu == SimConfig().imu


@pytest.mark.parametrize(
    ("imu", "message"),
    [
        ({"rates": 200.0}, r"imu: unknown keys \['rates'\]"),
        ({"rate": "fast"}, r"imu\.rate: 'fast' is not valid"),
        ({"rate": 300.0}, r"imu\.rate: 300 Hz is not the physics rate"),
        ({"rate": 2000.0}, r"imu\.rate: 2000 Hz"),
        ({"rate": 0.0}, r"imu\.rate must be positive"),
        ({"gyro_noise_density": -1e-5}, r"imu\.gyro_noise_density must not be negative"),
        ({"accel_turn_on_bias": float("nan")}, r"imu\.accel_turn_on_bias must not be negative"),
        ({"position": [0.1, 0.2]}, r"imu\.position: expected 3 values, got 2"),
        ({"rpy": [0.0, "x", 0.0]}, r"imu\.rpy\[1\]: 'x' is not valid"),
        ({"seed": 1.5}, r"imu\.seed: 1\.5 is not valid"),
        ({"bias_time": 0.0}, r"imu\.bias_time must be positive"),
        ("noisy", r"imu: expected a mapping"),
    ],
)
def test_bad_imu_config_names_the_key(imu, message: str) -> None:
    with pytest.raises(SimConfigError, match=message):
        parse_sim_config({"imu": imu})


def test_imu_config_accepts_a_rate_on_the_physics_grid() -> None:
    config = parse_sim_config({"physics": {"timestep": 0.002}, "imu": {"rate": 100, "seed": 3}})
    assert (config.imu.rate, config.imu.seed) == (100.0, 3)
    with pytest.raises(SimConfigError, match=r"imu\.rate: 200 Hz is not the physics rate 500 Hz"):
        parse_sim_config({"physics": {"timestep": 0.002}})
