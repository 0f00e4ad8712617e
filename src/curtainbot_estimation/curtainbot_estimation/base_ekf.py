"""Error-state EKF of the base: IMU propagation with gyro and accelerometer bias states, the
stance feet as points fixed in `odom` that the legs' kinematics measure in the base frame.

The formulation of Bloesch et al., "State Estimation for Legged Robots: Consistent Fusion of
Leg Kinematics and IMU" (RSS 2012), which Pronto's leg odometry on the hydraulic HyQ builds on.

Nominal state: rotation R (odom <- base), position p and velocity v of the base in odom, gyro
bias b_g and accelerometer bias b_a (base axes), foot points d_i in odom. Error state, 15 + 3n:
[dtheta, dp, dv, db_g, db_a, dd_1 .. dd_n] with the rotation perturbed on the right,
R_true = R exp(dtheta). The IMU is taken at the base origin on base_link's axes: the lever arm's
centripetal term (|w|^2 r, under 1 mg at this machine's 0.1 rad/s) is below the accelerometer's
bias and left out; the node rotates the measurements from the IMU's mounting.

A foot enters the filter at touchdown (its point initialised from the kinematics, with the
covariance that the base's own uncertainty gives it, as a landmark in EKF-SLAM) and leaves it
at lift-off. A stance measurement whose innovation fails the chi-square gate (a slipping foot)
is not used, and the foot is re-anchored where it now is.

An absolute fix (a total station's prism on the base, measured in odom) arrives after its
latency: it is compared with the prism as it was, the state carried back by the fix's age
along its velocities; one beyond its chi-square gate is an outlier, not used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.linalg import cho_factor, cho_solve
from scipy.stats import chi2

GRAVITY = np.array([0.0, 0.0, -9.81])  # [m/s^2] in odom
THETA, POS, VEL, BG, BA = (slice(3 * k, 3 * k + 3) for k in range(5))
BASE_DIM = 15


@dataclass(frozen=True)
class EkfNoise:
    """Continuous-time noise densities and initial standard deviations (config/estimation.yaml)."""

    gyro_noise: float = 1.0e-4  # [rad/s/sqrt(Hz)] angle random walk (0.2 deg/sqrt(h) = 5.8e-5)
    accel_noise: float = 1.0e-3  # [m/s^2/sqrt(Hz)] velocity random walk
    gyro_bias_walk: float = 1.0e-6  # [rad/s^2/sqrt(Hz)] bias instability as a random walk
    accel_bias_walk: float = 1.0e-5  # [m/s^3/sqrt(Hz)]
    foot_walk: float = 1.0e-3  # [m/sqrt(s)] how far a stance foot may creep on the ground
    foot_kinematics: float = 2.0e-3  # [m] kinematic model error of a foot point, per axis
    initial_tilt: float = 0.01  # [rad] roll / pitch (the heading starts exact: it defines odom)
    initial_velocity: float = 0.01  # [m/s]
    initial_gyro_bias: float = 5.0e-4  # [rad/s] turn-on bias (about 100 deg/h)
    initial_accel_bias: float = 0.02  # [m/s^2] (2 mg)
    slip_gate: float = 0.999  # chi-square probability of a stance innovation (3 dof)
    fix_noise: float = 0.002  # [m] an absolute position fix's noise per axis (a total station's)
    fix_gate: float = 0.999  # chi-square probability of a fix's innovation (3 dof); beyond: an outlier


@dataclass(frozen=True)
class FootUpdate:
    """What one kinematics update did: feet used, feet rejected by the gate (re-anchored), and
    each foot's normalised innovation squared (NaN where the foot is not in stance)."""

    used: np.ndarray  # bool (n,)
    rejected: np.ndarray  # bool (n,)
    nis: np.ndarray  # (n,)


class BaseEkf:
    def __init__(self, noise: EkfNoise, n_feet: int) -> None:
        self.noise = noise
        self.n_feet = n_feet
        self.dim = BASE_DIM + 3 * n_feet
        self.rotation = np.eye(3)
        self.position = np.zeros(3)
        self.velocity = np.zeros(3)
        self.gyro_bias = np.zeros(3)
        self.accel_bias = np.zeros(3)
        self.feet = np.zeros((n_feet, 3))
        self.in_contact = np.zeros(n_feet, dtype=bool)
        self.covariance = np.zeros((self.dim, self.dim))
        self.angular_velocity = np.zeros(3)  # [rad/s] base axes, bias-corrected (the last IMU sample)
        self.imu_period = 0.002  # [s] of the last IMU sample (its white noise's variance is density^2 / period)
        self.gate = chi2.ppf(noise.slip_gate, 3)
        self.fix_gate = chi2.ppf(noise.fix_gate, 3)

    # Set-up -------------------------------------------------------------------------------
    def initialize(self, rotation: np.ndarray, position: np.ndarray, velocity: np.ndarray | None = None) -> None:
        """The base's pose (and velocity) at start, e.g. levelled from the accelerometer; no foot
        in stance until the first kinematics update."""
        n = self.noise
        self.rotation = np.array(rotation, dtype=float)
        self.position = np.array(position, dtype=float)
        self.velocity = np.zeros(3) if velocity is None else np.array(velocity, dtype=float)
        self.gyro_bias = np.zeros(3)
        self.accel_bias = np.zeros(3)
        self.in_contact[:] = False
        self.covariance = np.zeros((self.dim, self.dim))
        # Roll and pitch are uncertain about odom's horizontal axes; odom's origin and heading are
        # the robot's own at start (REP 105), so position and heading start exact.
        horizontal = np.diag([1.0, 1.0, 0.0]) * n.initial_tilt**2
        self.covariance[THETA, THETA] = self.rotation.T @ horizontal @ self.rotation
        for block, sigma in (
            (VEL, n.initial_velocity),
            (BG, n.initial_gyro_bias),
            (BA, n.initial_accel_bias),
        ):
            self.covariance[block, block] = sigma**2 * np.eye(3)

    # Propagation ---------------------------------------------------------------------------
    def propagate(self, gyro: np.ndarray, accel: np.ndarray, dt: float) -> None:
        """One IMU sample [rad/s], [m/s^2] (specific force, base axes) over dt [s]."""
        omega = np.asarray(gyro, dtype=float) - self.gyro_bias
        force = np.asarray(accel, dtype=float) - self.accel_bias
        self.angular_velocity = omega
        self.imu_period = dt
        rotation = self.rotation
        acceleration = rotation @ force + GRAVITY
        phi = self.transition(omega, force, dt)
        self.position = self.position + self.velocity * dt + 0.5 * acceleration * dt**2
        self.velocity = self.velocity + acceleration * dt
        self.rotation = rotation @ pin.exp3(omega * dt)
        self.covariance = phi @ self.covariance @ phi.T + self._process_noise(dt)
        self.covariance = 0.5 * (self.covariance + self.covariance.T)

    def transition(self, omega: np.ndarray, force: np.ndarray, dt: float) -> np.ndarray:
        """The error state's transition over dt (first order in dt, the rotation's exact)."""
        phi = np.eye(self.dim)
        r_force = self.rotation @ pin.skew(force)
        phi[THETA, THETA] = pin.exp3(-omega * dt)
        phi[THETA, BG] = -pin.Jexp3(omega * dt) * dt
        phi[VEL, THETA] = -r_force * dt
        phi[VEL, BA] = -self.rotation * dt
        phi[POS, VEL] = np.eye(3) * dt
        phi[POS, THETA] = -0.5 * r_force * dt**2
        phi[POS, BA] = -0.5 * self.rotation * dt**2
        return phi

    def _process_noise(self, dt: float) -> np.ndarray:
        n = self.noise
        q = np.zeros(self.dim)
        q[THETA] = n.gyro_noise**2 * dt
        q[VEL] = n.accel_noise**2 * dt
        q[BG] = n.gyro_bias_walk**2 * dt
        q[BA] = n.accel_bias_walk**2 * dt
        for i in np.flatnonzero(self.in_contact):
            q[self._foot(i)] = n.foot_walk**2 * dt
        return np.diag(q)

    def move_feet(self, displacement: np.ndarray) -> None:
        """Shift the anchored stance feet by a known displacement (n, 3) [m] in odom: a foot's
        sphere rolling as its leg tilts (leg_odometry), not a slip."""
        self.feet[self.in_contact] += np.asarray(displacement, dtype=float)[self.in_contact]

    # Kinematics update ---------------------------------------------------------------------
    def update_feet(self, feet_in_base: np.ndarray, covariances: np.ndarray, in_contact: np.ndarray) -> FootUpdate:
        """Feet positions in the base frame from the legs' kinematics (n, 3), their covariances
        from the joint noise (n, 3, 3), and which feet stand. Lift-off removes a foot, touchdown
        anchors it; the stance feet already anchored are measured."""
        in_contact = np.asarray(in_contact, dtype=bool)
        feet_in_base = np.asarray(feet_in_base, dtype=float)
        measured = np.asarray(covariances, dtype=float) + self.noise.foot_kinematics**2 * np.eye(3)
        for i in np.flatnonzero(self.in_contact & ~in_contact):
            self._remove_foot(i)
        stance = np.flatnonzero(self.in_contact & in_contact)
        nis = np.full(self.n_feet, np.nan)
        rejected = np.zeros(self.n_feet, dtype=bool)
        for i in stance:
            innovation, s_i = self._foot_innovation(i, feet_in_base[i], measured[i])
            nis[i] = innovation @ cho_solve(cho_factor(s_i), innovation)
            rejected[i] = nis[i] > self.gate
        used = np.zeros(self.n_feet, dtype=bool)
        used[stance] = ~rejected[stance]
        if used.any():
            self._update(np.flatnonzero(used), feet_in_base, measured)
        for i in np.flatnonzero(rejected):  # slipped: the foot stands somewhere else now
            self._remove_foot(i)
            self._anchor_foot(i, feet_in_base[i], measured[i])
        for i in np.flatnonzero(~self.in_contact & in_contact):
            self._anchor_foot(i, feet_in_base[i], measured[i])
        return FootUpdate(used, rejected, nis)

    def measurement_jacobian(self, i: int) -> np.ndarray:
        """d h_i / d(error state) of h_i = R^T (d_i - p), the foot in the base frame (3, dim)."""
        h = self.rotation.T @ (self.feet[i] - self.position)
        jacobian = np.zeros((3, self.dim))
        jacobian[:, THETA] = pin.skew(h)
        jacobian[:, POS] = -self.rotation.T
        jacobian[:, self._foot(i)] = self.rotation.T
        return jacobian

    def _foot_innovation(self, i: int, z: np.ndarray, noise: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One stance foot's innovation and its covariance S_i, for the slip gate."""
        h_i = self.measurement_jacobian(i)
        predicted = self.rotation.T @ (self.feet[i] - self.position)
        return z - predicted, h_i @ self.covariance @ h_i.T + noise

    def _update(self, feet: np.ndarray, feet_in_base: np.ndarray, measured: np.ndarray) -> None:
        h = np.vstack([self.measurement_jacobian(i) for i in feet])
        predicted = np.concatenate([self.rotation.T @ (self.feet[i] - self.position) for i in feet])
        innovation = feet_in_base[feet].reshape(-1) - predicted
        noise = np.zeros((3 * len(feet), 3 * len(feet)))
        for k, i in enumerate(feet):
            noise[3 * k : 3 * k + 3, 3 * k : 3 * k + 3] = measured[i]
        self._correct(h, innovation, noise)

    # Absolute fix --------------------------------------------------------------------------
    def fix_jacobian(self, lever: np.ndarray, age: float) -> tuple[np.ndarray, np.ndarray]:
        """The point at `lever` (base_link) as it was `age` [s] ago, carried back along the
        state's velocities (a total station's latency: 50-150 ms, 5-15 mm at a walk), and its
        Jacobian in the error state."""
        lever_then = pin.exp3(-self.angular_velocity * age) @ np.asarray(lever, dtype=float)
        predicted = self.position - self.velocity * age + self.rotation @ lever_then
        jacobian = np.zeros((3, self.dim))
        jacobian[:, THETA] = -self.rotation @ pin.skew(lever_then)
        jacobian[:, POS] = np.eye(3)
        jacobian[:, VEL] = -age * np.eye(3)
        return predicted, jacobian

    def update_fix(self, point: np.ndarray, lever: np.ndarray, age: float) -> tuple[float, bool]:
        """A point on the base at `lever` measured in odom `age` [s] ago: (its NIS, used). An
        innovation beyond the chi-square gate (a reflection, a jump after the sight was
        blocked) is not used."""
        predicted, h = self.fix_jacobian(lever, age)
        innovation = np.asarray(point, dtype=float) - predicted
        noise = self.noise.fix_noise**2 * np.eye(3)
        s = h @ self.covariance @ h.T + noise
        nis = float(innovation @ cho_solve(cho_factor(s), innovation))
        if nis > self.fix_gate:
            return nis, False
        self._correct(h, innovation, noise)
        return nis, True

    def _correct(self, h: np.ndarray, innovation: np.ndarray, noise: np.ndarray) -> None:
        p = self.covariance
        ph = p @ h.T
        s = h @ ph + noise
        gain = cho_solve(cho_factor(s), ph.T).T  # K = P H^T S^-1, S symmetric positive definite
        correction = gain @ innovation
        a = np.eye(self.dim) - gain @ h
        self.covariance = a @ p @ a.T + gain @ noise @ gain.T  # Joseph form: stays symmetric PD
        self.covariance = 0.5 * (self.covariance + self.covariance.T)
        self._inject(correction)

    def _inject(self, dx: np.ndarray) -> None:
        self.rotation = self.rotation @ pin.exp3(dx[THETA])
        self.position = self.position + dx[POS]
        self.velocity = self.velocity + dx[VEL]
        self.gyro_bias = self.gyro_bias + dx[BG]
        self.accel_bias = self.accel_bias + dx[BA]
        for i in np.flatnonzero(self.in_contact):
            self.feet[i] = self.feet[i] + dx[self._foot(i)]

    def _anchor_foot(self, i: int, z: np.ndarray, noise: np.ndarray) -> None:
        """d_i = p + R z, with d_i's error = dp - R [z]x dtheta + R dz correlated with the base's."""
        foot = self._foot(i)
        self.feet[i] = self.position + self.rotation @ z
        a = np.zeros((3, self.dim))
        a[:, POS] = np.eye(3)
        a[:, THETA] = -self.rotation @ pin.skew(z)
        p = self.covariance
        cross = a @ p
        self.covariance[foot, :] = cross
        self.covariance[:, foot] = cross.T
        self.covariance[foot, foot] = a @ p @ a.T + self.rotation @ noise @ self.rotation.T
        self.in_contact[i] = True

    def _remove_foot(self, i: int) -> None:
        foot = self._foot(i)
        self.covariance[foot, :] = 0.0
        self.covariance[:, foot] = 0.0
        self.in_contact[i] = False

    @staticmethod
    def _foot(i: int) -> slice:
        return slice(BASE_DIM + 3 * i, BASE_DIM + 3 * i + 3)

    # Output --------------------------------------------------------------------------------
    def pose_covariance(self) -> np.ndarray:
        """6x6 covariance of (position in odom, rotation error in base axes), ROS Odometry's order."""
        index = np.r_[3:6, 0:3]
        return self.covariance[np.ix_(index, index)]

    def twist_covariance(self) -> np.ndarray:
        """6x6 covariance of (linear velocity in base axes, angular velocity in base axes)."""
        r = self.rotation.T
        linear = r @ self.covariance[VEL, VEL] @ r.T
        angular = self.covariance[BG, BG] + self.noise.gyro_noise**2 / self.imu_period * np.eye(3)
        out = np.zeros((6, 6))
        out[:3, :3], out[3:, 3:] = linear, angular
        return out
