"""The simulated machine: cylinder forces reach MuJoCo's joints through the cylinder geometry,
the robot starts in static equilibrium, the panel moves between its holders as documented."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from curtainbot_model.cylinder_geometry import CylinderGeometry
from curtainbot_sim.machine import MujocoPlant


def test_piston_forces_become_joint_torques_by_virtual_work(robot, make_machine) -> None:
    machine = make_machine()
    plant: MujocoPlant = machine.plant
    rng = np.random.default_rng(3)
    forces = rng.uniform(-5e4, 5e4, len(robot.cylinders))
    data = machine.data
    q_before = machine.joint_positions
    plant.measure()
    data.qfrc_applied[:] = 0.0
    plant.step(forces, machine.model.opt.timestep)
    applied = data.qfrc_applied[machine.scene.joint_dof]
    # Independent per-cylinder geometry (the triangle of pins), torque = F dL/dtheta.
    expected = np.zeros(len(robot.joint_names))
    for c, spec in enumerate(robot.cylinders):
        geometry = CylinderGeometry(spec, robot.joint(spec.joint))
        j = robot.joint_names.index(spec.joint)
        expected[j] += geometry.joint_torque(float(q_before[j]), float(forces[c]))
    assert applied == pytest.approx(expected, rel=1e-6, abs=1e-3)
    # And the measured rod velocities are dL/dt of the measured lengths.
    dt = 1e-6
    q = machine.joint_positions
    lengths = machine.cylinders.lengths(q)
    ahead = machine.cylinders.lengths(q + dt * machine.joint_velocities)
    assert plant.velocity == pytest.approx((ahead - lengths) / dt, rel=1e-4, abs=1e-7)


def test_starts_in_static_equilibrium_with_the_valves_closed(robot, make_machine) -> None:
    machine = make_machine()
    start_base = machine.base_pose().position
    start_q = machine.joint_positions
    carried = []
    for _ in range(500):  # 1 s, axes DISABLED: valves centred, the oil holds the load
        machine.advance(0.002)
        carried.append(machine.foot_contact_forces().sum())
    weight = robot.total_mass() * 9.81
    # Averaged over the last 0.5 s: the feet stick (no-slip friction), the trunk rocks a little.
    assert np.mean(carried[250:]) == pytest.approx(weight, rel=0.01)
    # The soft ground contact settles by a few mm; the cylinders themselves hold (< 1 mrad).
    assert np.linalg.norm(machine.base_pose().position - start_base) < 5e-3
    assert np.abs(machine.joint_positions - start_q).max() < 1e-3


def _panel_in_ee(machine) -> np.ndarray:
    ee, panel = machine.ee_pose(), machine.panel_pose()
    rotation = machine.data.xmat[machine.scene.ee_body].reshape(3, 3)
    return rotation.T @ (panel.position - ee.position)


def test_suction_picks_the_panel_without_a_jump_and_holds_it(robot, make_machine) -> None:
    machine = make_machine()
    offset = np.asarray(robot.payload_com_in_ee)
    assert _panel_in_ee(machine) == pytest.approx(offset, abs=1e-9)  # waits on its rack at the cup
    assert machine.set_suction(True) == "panel picked"
    eq = machine.scene.equality
    assert machine.data.eq_active[eq["suction"]] and not machine.data.eq_active[eq["rack"]]
    for _ in range(250):
        machine.advance(0.002)
    # Held with the rigidity of a suction cup: under a mm of give with the 100 kg panel.
    assert np.linalg.norm(_panel_in_ee(machine) - offset) < 1e-3


def test_suction_out_of_reach_catches_nothing(make_machine) -> None:
    machine = make_machine()
    machine.data.qpos[machine.scene.panel_qpos] += 0.1  # the panel 10 cm away along x
    mujoco.mj_forward(machine.model, machine.data)
    assert "away" in machine.set_suction(True)
    assert not machine.data.eq_active[machine.scene.equality["suction"]]


def test_release_at_the_mark_mounts_elsewhere_drops(make_machine, scenarios) -> None:
    mount = scenarios["wall_standing"].mount
    machine = make_machine("wall_standing")
    machine.set_suction(True)
    # Put the held panel at its mark: move the free panel there and re-weld.
    panel_at_mark = mount.position + mount.rotation @ machine._panel_offset
    a = machine.scene.panel_qpos
    machine.set_suction(False)
    machine.data.qpos[a : a + 3] = panel_at_mark
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, mount.rotation.reshape(9))
    machine.data.qpos[a + 3 : a + 7] = quat
    mujoco.mj_forward(machine.model, machine.data)
    machine.data.eq_active[machine.scene.equality["suction"]] = 1  # held there
    machine.suction = True
    assert machine.set_suction(False).startswith("panel mounted 0.0 mm")
    for _ in range(100):
        machine.advance(0.002)
    assert np.linalg.norm(machine.panel_pose().position - panel_at_mark) < 1e-3

    dropped = make_machine("wall_standing")
    dropped.set_suction(True)
    assert "falls" in dropped.set_suction(False)
    height = dropped.panel_pose().position[2]
    for _ in range(100):
        dropped.advance(0.002)
    assert dropped.panel_pose().position[2] < height - 0.02


def _contact_points(machine) -> np.ndarray:
    """Horizontal positions of the foot spheres' lowest points [m] (6 x 2)."""
    radius = machine.robot.legs[0].foot_radius
    return (machine.foot_positions() - [0.0, 0.0, radius])[:, :2]


@pytest.mark.parametrize(("push", "slides"), [(0.3, False), (1.2, True)])
def test_feet_hold_inside_the_friction_cone_and_slide_outside(robot, make_machine, push: float, slides: bool) -> None:
    """Coulomb friction (mu 0.8): a sideways push of 0.3 x the weight on the trunk leaves the
    feet where they are (no creep of a soft friction constraint); 1.2 x the weight drags the
    whole robot."""
    machine = make_machine()
    for _ in range(100):  # settle on the ground, valves closed
        machine.advance(0.002)
    start = _contact_points(machine)
    machine.data.xfrc_applied[machine.scene.base_body, 1] = push * robot.total_mass() * robot.gravity
    for _ in range(500):  # 1 s
        machine.advance(0.002)
    travel = np.linalg.norm(_contact_points(machine) - start, axis=1)
    if slides:
        assert travel.min() > 0.05
    else:
        assert travel.max() < 5e-4
