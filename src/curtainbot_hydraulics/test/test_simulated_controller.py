"""The simulated controller's hydraulics standalone: convergence, limits, pressures from the load."""

from __future__ import annotations

import numpy as np
import pytest

from curtainbot_hydraulics.servo_valve_model import RodPlant, ServoParameters, ServoValveModel


@pytest.fixture
def servo(robot):
    return ServoValveModel(robot.cylinders)


def _run(servo, plant, target, seconds, dt=0.001, target_velocity=None):
    n = len(target)
    for _ in range(round(seconds / dt)):
        u = servo.spool_command(
            plant.extension,
            plant.velocity,
            target,
            np.zeros(n) if target_velocity is None else target_velocity,
            np.full(n, np.nan),
            np.full(n, np.inf),
            np.ones(n, bool),
        )
        plant.step(servo.step(dt, u, plant.extension, plant.velocity), dt)


def test_position_converges_within_the_deadband_and_pressures_carry_the_load(robot, servo) -> None:
    stroke = servo.stroke
    load = np.linspace(-10000.0, 10000.0, 30)
    servo.preload(load)
    plant = RodPlant(stroke, 0.5 * stroke, load_force=load)
    target = 0.5 * stroke + 0.04
    _run(servo, plant, target, 2.0)
    error = np.abs(plant.extension - target)
    assert np.all(error <= servo.p.deadband + 1e-4)
    # At rest the piston force equals the load: p_A A_A - p_B A_B = F_load (first principles).
    force = servo.pressure_a * servo.area_a - servo.pressure_b * servo.area_b
    np.testing.assert_allclose(force, load, atol=50.0)
    assert np.all(servo.pressure_a >= 0) and np.all(servo.pressure_a <= 1.05 * servo.supply)


def test_speed_is_flow_limited_and_rods_stop_at_the_ends(robot, servo) -> None:
    stroke = servo.stroke
    plant = RodPlant(stroke, 0.5 * stroke)
    top = np.zeros(30)
    dt = 0.001
    start = plant.extension.copy()
    for _ in range(300):  # 0.3 s: no rod reaches its end yet
        u = servo.spool_command(
            plant.extension,
            plant.velocity,
            stroke + 1.0,
            np.zeros(30),
            np.full(30, np.nan),
            np.full(30, np.inf),
            np.ones(30, bool),
        )
        plant.step(servo.step(dt, u, plant.extension, plant.velocity), dt)
        top = np.maximum(top, plant.velocity)
    mean_speed = (plant.extension - start) / 0.3
    # After the start transient the rod travels at the flow-limited speed of a fully open valve.
    np.testing.assert_allclose(plant.velocity, servo.max_velocity, rtol=0.05)
    assert np.all(top <= 1.6 * servo.max_velocity), top / servo.max_velocity  # bounded start overshoot
    assert np.all(mean_speed >= 0.7 * servo.max_velocity), mean_speed / servo.max_velocity
    for _ in range(2000):
        u = servo.spool_command(
            plant.extension,
            plant.velocity,
            stroke + 1.0,
            np.zeros(30),
            np.full(30, np.nan),
            np.full(30, np.inf),
            np.ones(30, bool),
        )
        plant.step(servo.step(dt, u, plant.extension, plant.velocity), dt)
    np.testing.assert_allclose(plant.extension, stroke)  # at the end stop, not beyond
    assert np.all(plant.velocity == 0.0)


def test_spool_follows_a_first_order_lag_of_the_valve_bandwidth(robot) -> None:
    servo = ServoValveModel(robot.cylinders, ServoParameters(valve_bandwidth=20.0))
    x = 0.5 * servo.stroke
    dt = 1e-4
    tau = 1.0 / (2 * np.pi * 20.0)
    steps = round(tau / dt)
    for _ in range(steps):
        servo.step(dt, np.ones(30), x, np.zeros(30))
    np.testing.assert_allclose(servo.spool, 1.0 - np.exp(-steps * dt / tau), rtol=1e-9)
    assert abs(steps * dt - tau) < dt


def test_open_loop_axes_stay_locked(robot, servo) -> None:
    """A centred closed-centre valve traps the oil: a load barely moves the rod (DISABLED / e-stop)."""
    stroke = servo.stroke
    plant = RodPlant(stroke, 0.5 * stroke, load_force=5000.0)
    servo.preload(np.full(30, 5000.0))
    start = plant.extension.copy()
    for _ in range(1000):
        plant.step(servo.step(0.001, np.zeros(30), plant.extension, plant.velocity), 0.001)
    assert np.all(np.abs(plant.extension - start) < 2e-3)


def test_external_plant_mode(robot, codec) -> None:
    """Without a plant the controller takes measured positions and returns forces (the MuJoCo hook)."""
    from curtainbot_hydraulics.bus_layout import build_layout
    from curtainbot_hydraulics.simulated_controller import SimulatedMotionController

    layout = build_layout("legs_left_right_arm", robot.cylinder_names)
    sim = SimulatedMotionController(robot, codec, layout, plant=None)
    x = 0.5 * sim.stroke
    sim.set_measurement(x, np.zeros(30))
    frames = sim.advance(0.005)
    assert sim.force.shape == (30,) and np.all(np.isfinite(sim.force))
    assert {codec.decode(fid, data).name for _, fid, data in frames} >= {"MC_Heartbeat", "MC_Feedback_leg1_coxa_cyl"}
    decoded = codec.decode(0x300, next(data for _, fid, data in frames if fid == 0x300)).signals
    assert decoded["position"] == pytest.approx(x[0], abs=1e-5)
