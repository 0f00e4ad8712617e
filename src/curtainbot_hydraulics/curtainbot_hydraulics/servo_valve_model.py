"""The motion controller's per-cylinder loops and the hydraulics they drive (vectorized).

Given each cylinder's *measured* extension and velocity (from any mechanical plant: the
standalone `RodPlant` or, later, MuJoCo's joints), the model runs what the controller
board runs - a position loop with velocity feed-forward and a deadband, a first-order
valve spool (its bandwidth), optional pressure limiting - and the hydraulics of a 4/3
closed-centre servo valve on a single-rod cylinder:

    Q_A = K_A u g(p_S - p_A) (u > 0) or K_A u g(p_A - p_T) (u < 0)      into chamber A
    Q_B = K_B u g(p_B - p_T) (u > 0) or K_B u g(p_S - p_B) (u < 0)      out of chamber B
    dp_A/dt = beta / V_A(x) (Q_A - A_A v),   dp_B/dt = beta / V_B(x) (A_B v - Q_B)

with g(dp) = dp / sqrt(|dp| + p_lam) (the turbulent orifice law, laminar near zero) and
V_A = V_0 + A_A x, V_B = V_0 + A_B (stroke - x). The pressures are integrated with a
linearized backward Euler step (stable at any step), so the chamber pressures follow the
load: the output is the piston force F = p_A A_A - p_B A_B that the plant must apply.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from curtainbot_model.config import CylinderSpec

_ROW_SIGN = np.array([[1.0], [-1.0]])  # chamber A flow in, chamber B flow out


@dataclass(frozen=True)
class ServoParameters:
    valve_bandwidth: float = 40.0  # [Hz] first-order spool response
    position_gain: float = 25.0  # [1/s] position loop: velocity command per m of error
    deadband: float = 2e-4  # [m] position error ignored by the loop
    force_gain: float = 0.2  # spool per unit of force error / capacity (force feed-forward and limiting)
    bulk_modulus: float = 7e8  # [Pa] effective, with hoses and entrained air
    dead_volume: float = 2e-4  # [m^3] per chamber: hoses and manifold
    laminar_pressure: float = 1e5  # [Pa] orifice law transition


class ServoValveModel:
    """Loops, spools and chamber pressures of N cylinders."""

    def __init__(self, specs: tuple[CylinderSpec, ...], parameters: ServoParameters | None = None) -> None:
        self.p = parameters or ServoParameters()
        self.area_a = np.array([s.cap_area for s in specs])
        self.area_b = np.array([s.annulus_area for s in specs])
        self.stroke = np.array([s.stroke for s in specs])
        self.max_velocity = np.array([s.max_velocity for s in specs])
        self.supply = np.array([s.supply_pressure for s in specs])
        self.tank = np.array([s.return_pressure for s in specs])
        self.max_push = np.array([s.max_push_force for s in specs])
        self.max_pull = np.array([s.max_pull_force for s in specs])
        # Valve flow gains: full spool, no load, extends at the flow-limited speed. Then
        # Q_A = A_A v, Q_B = A_B v, p_A A_A = p_B A_B and equal gains per area give
        # p_S - p_A = p_B - p_T, so p_A = (p_S + p_T) A_B / (A_A + A_B).
        no_load_a = (self.supply + self.tank) * self.area_b / (self.area_a + self.area_b)
        drop = np.sqrt(self.supply - no_load_a)
        self.gain_a = self.area_a * self.max_velocity / drop
        self.gain_b = self.area_b * self.max_velocity / drop
        self._relief = 1.05 * self.supply
        # Row-stacked (chamber A, chamber B) constants for `step`.
        self._gains = np.stack((self.gain_a, self.gain_b))
        self._neg_gains = -self._gains
        self._areas = np.stack((self.area_a, self.area_b))
        self._drop_open = np.stack((self.supply, -self.tank))  # A: p_S - p_A, B: p_B - p_T
        self._drop_closed = np.stack((-self.tank, self.supply))  # A: p_A - p_T, B: p_S - p_B
        n = len(specs)
        self.spool = np.zeros(n)  # [-1, 1]
        # Neutral pressures: balanced at rest, halfway between supply and tank on the A side.
        self.pressure_a = 0.5 * (self.supply + self.tank)
        self.pressure_b = self.pressure_a * self.area_a / self.area_b

    @property
    def force(self) -> np.ndarray:
        """Piston forces [N] from the chamber pressures; positive pushes."""
        return self.pressure_a * self.area_a - self.pressure_b * self.area_b

    def preload(self, load_force: np.ndarray) -> None:
        """Set the chamber pressures that hold `load_force` [N] at rest (a cylinder already under load)."""
        load = np.asarray(load_force, dtype=float)
        mid = 0.5 * (self.supply + self.tank)
        self.pressure_b = np.clip(mid - 0.5 * load / self.area_b, self.tank, self.supply)
        self.pressure_a = np.clip((load + self.pressure_b * self.area_b) / self.area_a, self.tank, self.supply)

    def spool_command(
        self,
        extension: np.ndarray,
        velocity: np.ndarray,
        target_extension: np.ndarray,
        target_velocity: np.ndarray,
        force_ff: np.ndarray,
        force_limit: np.ndarray,
        closed_loop: np.ndarray,
    ) -> np.ndarray:
        """The spool command of the position loop (0 where the loop is open: valve centred)."""
        error = target_extension - extension
        error = np.where(np.abs(error) <= self.p.deadband, 0.0, error - np.sign(error) * self.p.deadband)
        velocity_command = np.minimum(
            np.maximum(target_velocity + self.p.position_gain * error, -self.max_velocity), self.max_velocity
        )
        command = velocity_command / self.max_velocity
        force = self.force
        capacity = np.where(force_ff >= 0.0, self.max_push, self.max_pull)
        with_ff = np.isfinite(force_ff)
        if with_ff.any():  # (all NaN: the term is zero)
            command = command + self.p.force_gain * np.where(
                with_ff, (np.where(with_ff, force_ff, 0.0) - force) / capacity, 0.0
            )
        # Pressure limiting: push the spool back when |F| exceeds the limit.
        limited = np.isfinite(force_limit)
        if limited.any():  # (none limited: nothing to push back)
            excess = np.where(limited, np.abs(force) - np.where(limited, force_limit, 0.0), 0.0)
            command = np.where(excess > 0.0, command - np.sign(force) * excess / capacity * 5.0, command)
        return np.where(closed_loop, np.minimum(np.maximum(command, -1.0), 1.0), 0.0)

    def step(self, dt: float, spool_command: np.ndarray, extension: np.ndarray, velocity: np.ndarray) -> np.ndarray:
        """Advance spools and pressures by dt [s] at the measured extension [m] / velocity [m/s]; return F [N]."""
        p = self.p
        self.spool += (1.0 - math.exp(-2.0 * math.pi * p.valve_bandwidth * dt)) * (spool_command - self.spool)
        u = self.spool
        abs_u = np.abs(u)
        x = np.minimum(np.maximum(extension, 0.0), self.stroke)
        # Both chambers at once, as rows (A, B) of 2 x N arrays (the same arithmetic, row by row).
        travel = np.empty_like(self._gains)
        travel[0] = x
        travel[1] = self.stroke - x
        volume = p.dead_volume + self._areas * travel
        opening = u >= 0.0
        # The pressure drops across the metering edges: A from supply (u > 0) or to tank (u < 0),
        # B to tank (u > 0) or from supply (u < 0).
        signed = _ROW_SIGN * np.stack((self.pressure_a, self.pressure_b))
        drop = np.where(opening, self._drop_open - signed, signed + self._drop_closed)
        orifice, slope = self._orifice_and_slope(drop)
        flow = self._gains * u * orifice  # into A, out of B
        dflow = self._neg_gains * abs_u * slope  # derivatives of (flow into the chamber) w.r.t. its pressure
        stiffness = p.bulk_modulus / volume
        rate = stiffness * (_ROW_SIGN * (flow - self._areas * velocity))
        pressure = signed * _ROW_SIGN + dt * rate / (1.0 - dt * stiffness * dflow)
        pressure = np.minimum(np.maximum(pressure, 0.0), self._relief)
        self.pressure_a, self.pressure_b = pressure[0], pressure[1]
        return self.force

    def _orifice_and_slope(self, drop: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """`_orifice` and `_orifice_slope` at once (one |drop|, one root)."""
        lam = self.p.laminar_pressure
        magnitude = np.abs(drop)
        total = magnitude + lam
        root = np.sqrt(total)
        return drop / root, (0.5 * magnitude + lam) / (total * root)

    def _orifice(self, drop: np.ndarray) -> np.ndarray:
        return drop / np.sqrt(np.abs(drop) + self.p.laminar_pressure)

    def _orifice_slope(self, drop: np.ndarray) -> np.ndarray:
        magnitude = np.abs(drop) + self.p.laminar_pressure
        return (0.5 * np.abs(drop) + self.p.laminar_pressure) / magnitude**1.5


class RodPlant:
    """Standalone mechanics: each rod a mass with a constant load force, viscous friction and end stops.

    The stand-in for the robot's dynamics when the controller runs alone. The load force
    [N] is what the mechanism exerts on the rod (positive pulls it in, like a weight on a
    lifting cylinder).
    """

    def __init__(
        self,
        stroke: np.ndarray,
        extension: np.ndarray,
        moving_mass: float | np.ndarray = 200.0,
        load_force: float | np.ndarray = 0.0,
        viscous_friction: float = 3000.0,
    ) -> None:
        self.stroke = np.asarray(stroke, dtype=float)
        self.extension = np.clip(np.asarray(extension, dtype=float), 0.0, self.stroke).copy()
        self.velocity = np.zeros_like(self.extension)
        self.mass = np.broadcast_to(np.asarray(moving_mass, dtype=float), self.extension.shape).copy()
        self.load_force = np.broadcast_to(np.asarray(load_force, dtype=float), self.extension.shape).copy()
        self.viscous_friction = viscous_friction

    def step(self, force: np.ndarray, dt: float) -> None:
        """Semi-implicit Euler step with hydraulic force `force` [N]; rods stop at the stroke ends."""
        acceleration = (force - self.load_force - self.viscous_friction * self.velocity) / self.mass
        self.velocity = self.velocity + dt * acceleration
        self.extension = self.extension + dt * self.velocity
        low, high = self.extension <= 0.0, self.extension >= self.stroke
        self.velocity = np.where((low & (self.velocity < 0.0)) | (high & (self.velocity > 0.0)), 0.0, self.velocity)
        self.extension = np.minimum(np.maximum(self.extension, 0.0), self.stroke)
