"""The simulated machine: cylinder forces reach MuJoCo's joints through the cylinder geometry,
the robot starts in static equilibrium, the panel moves between its holders as documented."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from curtainbot_model.cylinder_geometry import CylinderGeometry
from curtainbot_sim.machine import CLIP_STIFFNESS, MujocoPlant
from curtainbot_sim.scene import weld_here
from curtainbot_sim.sim_config import SimConfig


def test_piston_forces_become_joint_torques_by_virtual_work(robot, make_machine, sim_with_errors) -> None:
    machine = make_machine(sim=sim_with_errors)
    plant: MujocoPlant = machine.plant
    rng = np.random.default_rng(3)
    forces = rng.uniform(-5e4, 5e4, len(robot.cylinders))
    data = machine.data
    q_before = machine.joint_positions
    plant.measure()
    data.qfrc_applied[:] = 0.0
    plant.step(forces, machine.model.opt.timestep)
    applied = data.qfrc_applied[machine.scene.joint_dof]
    # Independent per-cylinder geometry (the triangle of pins), torque = F dL/dtheta, at the
    # joint angles the cylinders are mounted for (the machine's zero offsets).
    offset = machine.errors.joint_zero_offset
    assert np.any(offset)  # the machine is not the model
    expected = np.zeros(len(robot.joint_names))
    for c, spec in enumerate(robot.cylinders):
        geometry = CylinderGeometry(spec, robot.joint(spec.joint))
        j = robot.joint_names.index(spec.joint)
        expected[j] += geometry.joint_torque(float(q_before[j] + offset[j]), float(forces[c]))
    assert applied == pytest.approx(expected, rel=1e-6, abs=1e-3)
    # And the measured rod velocities are dL/dt of the measured lengths.
    dt = 1e-6
    q = machine.joint_positions + offset
    lengths = machine.cylinders.lengths(q)
    ahead = machine.cylinders.lengths(q + dt * machine.joint_velocities)
    assert plant.velocity == pytest.approx((ahead - lengths) / dt, rel=1e-4, abs=1e-7)


def test_starts_in_static_equilibrium_with_the_valves_closed(robot, make_machine, sim_with_errors) -> None:
    machine = make_machine(sim=sim_with_errors)
    start_base = machine.base_pose().position
    start_q = machine.joint_positions
    carried = []
    for _ in range(500):  # 1 s, axes DISABLED: valves centred, the oil holds the load
        machine.advance(0.002)
        carried.append(machine.foot_contact_forces().sum())
    weight = machine.model.body_subtreemass[machine.scene.base_body] * 9.81  # the machine's, not the model's
    assert weight != pytest.approx(robot.total_mass() * 9.81, rel=1e-3)
    # Averaged over the last 0.5 s: the feet stick (no-slip friction), the trunk rocks a little.
    assert np.mean(carried[250:]) == pytest.approx(weight, rel=0.01)
    # The soft ground contact settles by a few mm; the cylinders themselves hold (< 1.5 mrad:
    # 1.2 on this machine, whose chassis COM sits 2 cm off and loads the legs unevenly).
    assert np.linalg.norm(machine.base_pose().position - start_base) < 5e-3
    assert np.abs(machine.joint_positions - start_q).max() < 1.5e-3


def _panel_in_ee(machine) -> np.ndarray:
    ee, panel = machine.ee_pose(), machine.panel_pose()
    rotation = machine.data.xmat[machine.scene.ee_body].reshape(3, 3)
    return rotation.T @ (panel.position - ee.position)


def _run(machine, seconds: float) -> None:
    for _ in range(round(seconds / 0.002)):
        machine.advance(0.002)


def _suction(machine, on: bool) -> None:
    """The valve as PC_Gripper would switch it (the release as if the axes were ACTIVE)."""
    machine.controller.gripper.command(True, release_allowed=True)
    if not on:
        assert machine.controller.gripper.command(False, release_allowed=True)


def test_suction_picks_the_panel_without_a_jump_and_holds_it(robot, make_machine) -> None:
    machine = make_machine()
    offset = np.asarray(robot.payload_com_in_ee)
    assert _panel_in_ee(machine) == pytest.approx(offset, abs=1e-9)  # waits on its rack at the cup
    _suction(machine, True)
    machine.advance(0.002)
    eq = machine.scene.equality
    assert machine.holders() == ("rack", "suction") and machine.controller.gripper.panel_present
    # The rack lets go when the pump-down reaches the hold threshold: 0.3 ln 2 = 0.21 s.
    _run(machine, 0.19)
    assert machine.data.eq_active[eq["rack"]]
    _run(machine, 0.04)
    assert machine.holders() == ("suction",) and any("panel picked" in e for e in machine.events)
    _run(machine, 0.3)
    # Held with the rigidity of a suction cup: under a mm of give with the 100 kg panel.
    assert np.linalg.norm(_panel_in_ee(machine) - offset) < 1e-3


def test_suction_out_of_reach_catches_nothing(make_machine) -> None:
    machine = make_machine()
    machine.data.qpos[machine.scene.panel_qpos] += 0.1  # the panel 10 cm away along x, on its rack
    mujoco.mj_forward(machine.model, machine.data)
    weld_here(machine.model, machine.data, machine.scene.equality["rack"])
    _suction(machine, True)
    _run(machine, 0.1)
    assert not machine.data.eq_active[machine.scene.equality["suction"]]
    assert not machine.controller.gripper.panel_present and machine.controller.gripper.vacuum == 0.0


def test_the_cup_area_holds_100_kg_with_margin_and_slips_below_the_alarm(make_machine, sim_config) -> None:
    machine = make_machine()
    panel, weight = sim_config.panel, sim_config.panel.mass * machine.robot.gravity
    hold = machine.controller.gripper.p
    shear, pull = weight / (panel.cup_friction * panel.cup_area), weight / panel.cup_area  # wall / floor panel
    assert hold.supply_vacuum > 3.0 * shear and shear < hold.hold_threshold and pull < shear
    assert 0.0 <= machine.slip_vacuum() <= shear + 1e-6


def test_a_leak_alarms_first_then_the_panel_slips_and_falls(make_machine) -> None:
    machine = make_machine()
    _suction(machine, True)
    _run(machine, 1.0)
    assert machine.holders() == ("suction",)
    slip = machine.slip_vacuum()
    gripper = machine.controller.gripper
    assert slip < gripper.p.hold_threshold
    machine.controller.inject_vacuum_leak()
    alarm_at = None
    height = machine.panel_pose().position[2]
    while machine.holders():
        machine.advance(0.002)
        if alarm_at is None and gripper.vacuum_alarm:
            alarm_at = machine.time
        assert machine.time < 10.0
    assert alarm_at is not None and alarm_at < machine.time
    assert gripper.vacuum < slip and "slipped" in machine.events[-1] and not gripper.panel_present
    _run(machine, 0.2)
    assert machine.panel_pose().position[2] < height - 0.001  # onto its rack, 2 mm below (the robot never lifted it)


def _hold_panel_at(machine, mount, offset: np.ndarray) -> None:
    """Move the panel, held, to its mark + offset (suction weld off, moved, re-welded)."""
    eq, a = machine.scene.equality, machine.scene.panel_qpos
    machine.data.eq_active[eq["rack"]] = 0
    machine.data.eq_active[eq["suction"]] = 0
    machine.data.qpos[a : a + 3] = mount.position + mount.rotation @ machine._panel_offset + offset
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, mount.rotation.reshape(9))
    machine.data.qpos[a + 3 : a + 7] = quat
    machine.data.qvel[:] = 0.0
    mujoco.mj_forward(machine.model, machine.data)
    weld_here(machine.model, machine.data, eq["suction"])
    machine.data.eq_active[eq["suction"]] = 1


def test_a_panel_resting_on_the_cup_is_released_onto_its_clips(make_machine, scenarios, monkeypatch) -> None:
    """A ceiling panel lies on the cup: no vacuum is needed to hold it (slip vacuum 0). Vented
    below the hold threshold (the gripper then reports it no longer holds), the cup lets go
    onto the clips; before, it stayed welded, the retract pulled it out of its clips and it
    came down 155 mm with the arm (the ceiling experiment)."""
    mount = scenarios["wall_standing"].mount
    machine = make_machine("wall_standing")
    gripper = machine.controller.gripper
    gripper.command(True, release_allowed=True)
    gripper.panel_present, gripper.vacuum = True, gripper.p.supply_vacuum
    machine.model.opt.gravity[:] = 0.0  # the uncontrolled arm stays where it is put
    _hold_panel_at(machine, mount, np.array([0.0, 0.0, 0.010]))  # docking (as the test below)
    _run(machine, 0.4)
    _hold_panel_at(machine, mount, np.array([0.0, 0.0, 0.0005]))  # at its mark
    _run(machine, 0.25)
    assert machine.holders() == ("suction", "mount")
    monkeypatch.setattr(machine, "slip_vacuum", lambda: 0.0)  # the panel rests on the cup
    _suction(machine, False)
    while machine.holders() != ("mount",):
        machine.advance(0.002)
        assert machine.time < 3.0, f"still {machine.holders()} at {gripper.vacuum:.0f} Pa"
    assert 0.0 < gripper.vacuum < gripper.p.hold_threshold and "released onto its mount" in machine.events[-1]
    at_release = machine.panel_pose().position
    _run(machine, 0.3)
    assert np.linalg.norm(machine.panel_pose().position - at_release) < 5e-4  # the clips hold it (0.5 mm of spring)


def test_the_mount_engages_at_the_mark_before_the_release_elsewhere_the_panel_drops(make_machine, scenarios) -> None:
    mount = scenarios["wall_standing"].mount
    machine = make_machine("wall_standing")
    gripper = machine.controller.gripper
    gripper.command(True, release_allowed=True)
    gripper.panel_present, gripper.vacuum = True, gripper.p.supply_vacuum

    def hold_panel_at(offset: np.ndarray) -> None:
        _hold_panel_at(machine, mount, offset)

    # Gravity off while the panel is placed: the uncontrolled arm stays where it is put.
    gravity = machine.model.opt.gravity.copy()
    machine.model.opt.gravity[:] = 0.0
    # Held 10 mm short of its mark (still docking) for longer than mount_engage_time: no clip.
    hold_panel_at(np.array([0.0, 0.0, 0.010]))
    _run(machine, 0.4)
    assert machine.holders() == ("suction",), "clips caught short of the mark"
    hold_panel_at(np.array([0.0, 0.0, 0.0005]))  # within the clips' play
    _run(machine, 0.15)
    assert machine.holders() == ("suction",)  # not yet mount_engage_time at the mark
    _run(machine, 0.1)
    assert machine.holders() == ("suction", "mount") and "clipped" in machine.events[-1]
    # The clips' spring pushes a panel that moved out of place (0.5 mm up, at rest) back down.
    panel, a = machine.scene.panel_body, machine.scene.panel_qpos
    machine.data.qvel[:] = 0.0
    machine.data.qpos[a + 2] += 0.0005
    mujoco.mj_forward(machine.model, machine.data)
    offset = machine.data.xipos[panel] - machine._clip_anchor
    machine._set_clips(True)
    np.testing.assert_allclose(machine.data.xfrc_applied[panel, :3], -CLIP_STIFFNESS * offset, rtol=1e-6, atol=1e-6)
    assert offset[2] > 4e-4 and machine.data.xfrc_applied[panel, 2] < -0.8 * CLIP_STIFFNESS * 5e-4
    _suction(machine, False)
    while machine.holders() != ("mount",):  # vented below the slip vacuum: the cup lets go
        machine.advance(0.002)
        assert machine.time < 2.0
    assert "released onto its mount" in machine.events[-1]
    # The clips alone hold it, at its mark, in gravity.
    machine.model.opt.gravity[:] = gravity
    _run(machine, 0.3)
    assert machine._panel_error(mount.position, mount.rotation)[0] < 1e-3, "the clips hold the panel at its mark"

    dropped = make_machine("wall_standing")
    _suction(dropped, True)
    _run(dropped, 0.5)
    _suction(dropped, False)
    height = dropped.panel_pose().position[2]
    _run(dropped, 0.3)
    assert "falls" in dropped.events[-1] and not dropped.holders()
    assert dropped.panel_pose().position[2] < height - 0.02


def _contact_points(machine) -> np.ndarray:
    """Horizontal positions of the foot spheres' lowest points [m] (6 x 2)."""
    radius = machine.robot.legs[0].foot_radius
    return (machine.foot_positions() - [0.0, 0.0, radius])[:, :2]


@pytest.mark.parametrize(("push", "slides"), [(0.3, False), (1.2, True)])
def test_hard_friction_holds_inside_the_cone_and_slides_outside(
    robot, make_machine, sim_config, push: float, slides: bool
) -> None:
    """With the no-slip pass on (physics.noslip_iterations), Coulomb friction (mu 0.8): a
    sideways push of 0.3 x the weight on the trunk leaves the feet where they are (the soft
    friction constraint alone lets them creep 46 mm in this second); 1.2 x the weight drags
    the whole robot."""
    hard = dataclasses.replace(sim_config, physics=dataclasses.replace(sim_config.physics, noslip_iterations=10))
    machine = make_machine(sim=hard)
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


def test_the_gripper_and_lockstep_keys_of_sim_yaml_are_the_defaults(sim_config) -> None:
    defaults = SimConfig()
    for key in ("cup_area", "cup_friction", "mount_engage_time", "mount_engage_distance", "mount_engage_angle"):
        assert getattr(sim_config.panel, key) == getattr(defaults.panel, key), key
    assert sim_config.timing.lockstep_timeout == defaults.timing.lockstep_timeout
