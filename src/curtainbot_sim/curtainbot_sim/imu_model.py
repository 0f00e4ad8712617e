"""An industrial MEMS IMU's errors on MuJoCo's true gyro and accelerometer readings, ROS-free.

The state estimator must run on what the real machine measures, not on MuJoCo's exact
rates, so each sample of the true angular velocity w [rad/s] and specific force f [m/s^2]
(both in the IMU's axes) becomes

    measured = quantise(true + turn_on_bias + bias_walk + white)

per axis, independently for the gyro and the accelerometer:

- white: N(0, sigma^2) per sample with sigma = noise_density * sqrt(rate) - the angle
  (velocity) random walk of the datasheet, a density in [unit/sqrt(Hz)], band-limited to the
  sample rate's Nyquist band;
- bias_walk: the in-run bias drift (the datasheet's bias instability), a random walk that
  starts at 0 and steps N(0, instability^2 * period / bias_time) each sample, so that its
  1-sigma excursion after `bias_time` is the instability (the rate random walk density is
  instability / sqrt(bias_time)); a random walk, not the flicker noise that the Allan
  floor describes: it drifts without bound, the pessimistic choice for an estimator;
- turn_on_bias: N(0, turn_on^2) per axis, drawn once per run (the bias repeatability);
- quantise: round to the LSB when a resolution is given.

One numpy Generator (config.seed, or the seed given) draws everything in a fixed order, so a
seed gives the same run. The model knows nothing of time beyond its sample period: the
machine calls `measure` on its physics time grid every `steps_per_sample` steps.
"""

from __future__ import annotations

import math

import numpy as np

from curtainbot_sim.sim_config import ImuConfig

GYRO, ACCEL = 0, 1  # rows of the (2, 3) arrays: gyro [rad/s], accelerometer [m/s^2]


def rpy_matrix(rpy: tuple[float, float, float] | np.ndarray) -> np.ndarray:
    """URDF's fixed-axis roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll), the convention of the model's frames."""
    (cr, cp, cy), (sr, sp, sy) = np.cos(np.asarray(rpy, dtype=float)), np.sin(np.asarray(rpy, dtype=float))
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def imu_mounting(config: ImuConfig) -> tuple[np.ndarray, np.ndarray]:
    """imu_link in base_link: origin [m] and rotation (columns: imu_link's axes in base_link).

    A vector v_imu in the IMU's axes is R @ v_imu in base_link's; the estimator needs this
    (and the lever arm) to use imu/data, which carries no transform of its own."""
    return np.asarray(config.position, dtype=float), rpy_matrix(config.rpy)


class ImuModel:
    """Turns true gyro / accelerometer samples into an industrial MEMS IMU's measurements."""

    def __init__(self, config: ImuConfig, seed: int | None = None) -> None:
        self.config = config
        self.rate = config.rate
        self.period = 1.0 / config.rate
        self.rng = np.random.default_rng(config.seed if seed is None else seed)
        # Drawn first, so that a seed's turn-on bias does not depend on how many samples follow.
        turn_on = np.array([[config.gyro_turn_on_bias], [config.accel_turn_on_bias]])
        self.turn_on_bias: np.ndarray = turn_on * self.rng.standard_normal((2, 3))
        self.bias_walk = np.zeros((2, 3))
        density = np.array([[config.gyro_noise_density], [config.accel_noise_density]])
        self.white_sigma: np.ndarray = density[:, 0] * math.sqrt(self.rate)  # per sample (gyro, accel)
        instability = np.array([[config.gyro_bias_instability], [config.accel_bias_instability]])
        self.walk_sigma: np.ndarray = instability[:, 0] * math.sqrt(self.period / config.bias_time)  # per sample
        self._white = self.white_sigma[:, None]
        self._walk = self.walk_sigma[:, None]
        self.resolution = np.array([config.gyro_resolution, config.accel_resolution])

    @property
    def bias(self) -> np.ndarray:
        """The current total bias (2 x 3: gyro, accel), what an estimator has to find."""
        return self.turn_on_bias + self.bias_walk

    def variances(self) -> np.ndarray:
        """Per-sample variance of the white part (gyro, accel): sigma^2, plus LSB^2 / 12 when
        quantised (uniform rounding error), for sensor_msgs/Imu's covariances."""
        return self.white_sigma**2 + self.resolution**2 / 12.0

    def _quantise(self, values: np.ndarray) -> np.ndarray:
        for row, lsb in enumerate(self.resolution):
            if lsb > 0.0:
                values[..., row, :] = np.round(values[..., row, :] / lsb) * lsb
        return values

    def measure(self, gyro: np.ndarray, accel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One sample: the true angular velocity [rad/s] and specific force [m/s^2] in the IMU's
        axes in, the measured ones out (new arrays); the bias then walks one period."""
        draw = self.rng.standard_normal((2, 2, 3))  # [white, walk] x [gyro, accel] x xyz
        measured = np.array((gyro, accel), dtype=float) + self.turn_on_bias + self.bias_walk + self._white * draw[0]
        self.bias_walk = self.bias_walk + self._walk * draw[1]
        measured = self._quantise(measured)
        return measured[GYRO], measured[ACCEL]

    def measure_many(self, gyro: np.ndarray, accel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """n samples at once (n x 3 each), the same numbers as n calls of `measure` (the same
        draws in the same order): for long statistical runs."""
        gyro, accel = np.atleast_2d(gyro), np.atleast_2d(accel)
        n = len(gyro)
        draw = self.rng.standard_normal((n, 2, 2, 3))
        steps = np.concatenate((self.bias_walk[None], self._walk * draw[:, 1]))
        walks = np.add.accumulate(steps, axis=0)  # sequential: bit-identical to measure's +=
        measured = np.stack((gyro, accel), axis=1).astype(float) + self.turn_on_bias + walks[:-1]
        measured = measured + self._white * draw[:, 0]
        self.bias_walk = walks[-1].copy()
        measured = self._quantise(measured)
        return measured[:, GYRO], measured[:, ACCEL]
