"""The planner's nominal stream as the WBC sees it: the numbers behind config/wbc.yaml's
`plausibility:` defaults (src/curtainbot_wbc/README.md, "Plausibility limits").

`closed-loop <scenario|walk>`: the machine (MuJoCo) behind the driver core, the WBC core and
the planner core in one loop at the graph's rates, no ROS (as src/curtainbot_sim's
test_closed_loop); stands 2 s on the measured pose, then runs the scenario's installation
(or, for `walk`, a walk_to 1.5 m ahead, 0.3 m aside, turning 0.3 rad). The WBC's limits are
open; prints the largest target-to-measured distances, rates and trunk height per window.
`rates`: the largest target twists and accelerations of every plan kind, sampled at 100 Hz.

    bash -c 'source scripts/bootstrap.sh && python bench/wbc_nominal_margins.py closed-loop wall_walking'
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math

import numpy as np

from curtainbot_hydraulics.bus_layout import build_layout
from curtainbot_hydraulics.can_database import default_database_path
from curtainbot_hydraulics.codec import Codec
from curtainbot_hydraulics.driver_config import DriverConfig
from curtainbot_hydraulics.driver_core import HydraulicsDriverCore
from curtainbot_model.config import default_config_path, load_robot_config
from curtainbot_planner.installation_task import TaskType
from curtainbot_planner.motion_planner import MotionPlanner
from curtainbot_planner.planner_config import default_planner_config_path, load_planner_config
from curtainbot_sim.machine import SimulatedMachine
from curtainbot_sim.scenarios import carry_arm_positions, config_file, initial_state, load_scenarios
from curtainbot_sim.sim_config import load_sim_config
from curtainbot_wbc.config import default_wbc_config_path, load_wbc_config
from curtainbot_wbc.controller import WbcTargets, WholeBodyController
from curtainbot_wbc.dynamics import RobotState
from curtainbot_wbc.plausibility import PlausibilityLimits
from curtainbot_wbc.tasks import FootTarget, FrameTarget

PERIOD = 0.002  # [s] the WBC's and the simulation's period
DRIVER_EVERY = 5  # the driver's 200 Hz tick
START = 2.0  # [s] standing before the goal


def _targets(sample) -> WbcTargets:
    def frame(s) -> FrameTarget:
        rates = (s.velocity, s.angular_velocity, s.acceleration, s.angular_acceleration)
        return FrameTarget(s.position, s.rotation, *rates)

    ee = sample.end_effector
    return WbcTargets(
        frame(sample.trunk),
        frame(ee),
        [FootTarget(f.in_contact, f.position, f.velocity, f.acceleration) for f in sample.feet],
        ee.payload_mass,
    )


def _rates(targets: WbcTargets) -> dict[str, float]:
    tr, ee = targets.trunk, targets.end_effector
    norm = np.linalg.norm
    return {
        "trunk_linear_velocity": norm(tr.linear_velocity),
        "trunk_angular_velocity": norm(tr.angular_velocity),
        "trunk_linear_acceleration": norm(tr.linear_acceleration),
        "trunk_angular_acceleration": norm(tr.angular_acceleration),
        "end_effector_linear_velocity": norm(ee.linear_velocity),
        "end_effector_angular_velocity": norm(ee.angular_velocity),
        "end_effector_linear_acceleration": norm(ee.linear_acceleration),
        "end_effector_angular_acceleration": norm(ee.angular_acceleration),
        "foot_velocity": max(norm(f.velocity) for f in targets.feet),
        "foot_acceleration": max(norm(f.acceleration) for f in targets.feet),
    }


class Extremes:
    """Largest (smallest for *_min) value per key and window, with its time and phase."""

    def __init__(self) -> None:
        self.table: dict[str, dict[str, tuple[float, float, str]]] = {}

    def note(self, key: str, value: float, t: float, phase: str, window: str) -> None:
        entry = self.table.setdefault(key, {})
        best = entry.get(window)
        lower = key.endswith("_min")
        if best is None or (value < best[0] if lower else value > best[0]):
            entry[window] = (float(value), round(t, 3), phase)


def closed_loop(scenario_name: str, duration: float) -> dict:
    robot = load_robot_config(default_config_path())
    codec = Codec.from_file(default_database_path())
    driver_config = DriverConfig()
    walk = scenario_name == "walk"
    scenario = load_scenarios(config_file("scenarios.yaml", "curtainbot_sim"))["stand" if walk else scenario_name]
    layout = build_layout(driver_config.layout, robot.cylinder_names, driver_config.bitrate, driver_config.fd)
    machine = SimulatedMachine(
        robot,
        load_sim_config(config_file("sim.yaml", "curtainbot_sim")),
        codec,
        layout,
        initial_state(robot, scenario, carry_arm_positions()),
        with_panel=scenario.with_panel,
        mount=scenario.mount,
    )
    driver = HydraulicsDriverCore(driver_config, robot, codec, 0.0)
    config = load_wbc_config(default_wbc_config_path())
    config = dataclasses.replace(config, plausibility=PlausibilityLimits.unlimited())
    wbc = WholeBodyController(robot, config, machine.joint_positions)
    planner = MotionPlanner(robot, load_planner_config(default_planner_config_path()))
    arm = [robot.joint_names.index(n) for n in robot.joint_names if n.startswith(("arm", "manip"))]
    radius = robot.legs[0].foot_radius
    extremes, holds, to_machine = Extremes(), 0, []
    plan = offset = None
    enabled = started = suction = False
    k = 0
    while machine.time < duration:
        machine.receive_frames(to_machine)
        to_machine.clear()
        driver.handle_frames(machine.advance(PERIOD), machine.time)
        if k % DRIVER_EVERY == 0:
            to_machine += [(f.channel, f.frame_id, f.data) for f in driver.tick(machine.time)]
        k += 1
        if not enabled and machine.time > 0.1:
            to_machine += [(f.channel, f.frame_id, f.data) for f in driver.request_enable(machine.time)[1]]
            enabled = True
        feedback = driver.joint_feedback()
        if feedback is None:
            continue
        now, base = machine.time, machine.base_pose()
        linear, angular = machine.base_twist()
        w, x, y, z = base.quaternion
        state = RobotState(base.position, np.array([x, y, z, w]), linear, angular, feedback.position, feedback.velocity)
        if plan is None:  # the planner's first plan: stand on the measured planar pose
            yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
            start = planner.standing_start(0.0, base.position[0], base.position[1], yaw, feedback.position[arm])
            plan, offset = planner.plan_stand(start), now
        if not started and now > START:
            sample = plan.sample(now - offset)
            tr = sample.trunk
            px, py, pz = tr.position
            start = planner.standing_start(0.0, px, py, tr.rpy[2], feedback.position[arm], z=pz)
            if walk:
                motion = planner.plan_walk_to(start, tr.position[:2] + np.array([1.5, 0.3]), tr.rpy[2] + 0.3)
            else:
                goal = scenario.goal
                velocity = np.asarray(goal.walk_velocity, dtype=float)
                adjustment = np.asarray(goal.angle_adjustment, dtype=float)
                motion = planner.plan_installation(
                    start,
                    TaskType(int(goal.task)),
                    np.asarray(goal.target_position, dtype=float),
                    goal.target_rotation,
                    goal.panel_mass,
                    velocity if np.any(velocity) else None,
                    angle_adjustment=adjustment if np.any(adjustment) else None,
                )
            plan, offset, started = motion.plan, now, True
        sample = plan.sample(now - offset)
        if bool(sample.end_effector.suction_on) != suction:
            suction = bool(sample.end_effector.suction_on)
            machine.set_suction(suction)
        targets = _targets(sample)
        command = wbc.step(state, targets)
        to_machine += [
            (f.channel, f.frame_id, f.data)
            for f in driver.handle_command(
                robot.joint_names, command.joint_positions, command.joint_velocities, command.joint_torques, now
            )
        ]
        if command.fallback_active:
            holds += 1
            continue
        window = "first_second" if now < 1.0 else ("stand" if not started else "goal")
        phase = sample.end_effector.phase or plan.kind
        errors = {e.name: e for e in command.task_errors}
        values = {
            "end_effector_position": errors["end_effector"].linear,
            "end_effector_orientation": errors["end_effector"].angular,
            "trunk_position": errors["trunk"].linear,
            "trunk_orientation": errors["trunk"].angular,
            "swing_foot_position": errors["swing_feet"].linear,
            **_rates(targets),
        }
        dyn = wbc.dynamics  # at this cycle's measured state
        stance = [dyn.frame(dyn.foot_frames[i]).position[2] for i, f in enumerate(targets.feet) if f.in_contact]
        height = targets.trunk.position[2] - (float(np.mean(stance)) - radius)
        values["trunk_height_min"] = values["trunk_height_max"] = height
        for key, value in values.items():
            extremes.note(key, value, now, phase, window)
    return {"scenario": scenario_name, "machine_time": machine.time, "holds": holds, "extremes": extremes.table}


def plan_rates() -> dict:
    robot = load_robot_config(default_config_path())
    planner = MotionPlanner(robot, load_planner_config(default_planner_config_path()))
    scenarios = load_scenarios(config_file("scenarios.yaml", "curtainbot_sim"))

    def start(x: float = 0.0, y: float = 0.0, yaw: float = 0.0):
        return planner.standing_start(0.0, x, y, yaw)

    plans = {
        "walk_to 4 m": planner.plan_walk_to(start(), np.array([4.0, 0.0]), 0.0).plan,
        "walk_to 3 m aside, 180 deg": planner.plan_walk_to(start(), np.array([0.0, 3.0]), math.pi).plan,
        "turn 360 deg": planner.plan_turn(start(), 2 * math.pi).plan,
        "cmd_vel vx limit": planner.plan_velocity(start(), np.array([1.0, 0.0, 0.0])).plan,
        "cmd_vel wz limit": planner.plan_velocity(start(), np.array([0.0, 0.0, 1.0])).plan,
    }
    for name, scenario in scenarios.items():
        goal = scenario.goal
        if goal.action != "install_panel":
            continue
        velocity, adjustment = np.asarray(goal.walk_velocity, float), np.asarray(goal.angle_adjustment, float)
        plans[name] = planner.plan_installation(
            start(*scenario.start),
            TaskType(int(goal.task)),
            np.asarray(goal.target_position, dtype=float),
            goal.target_rotation,
            goal.panel_mass,
            velocity if np.any(velocity) else None,
            angle_adjustment=adjustment if np.any(adjustment) else None,
        ).plan
    extremes = Extremes()
    for name, plan in plans.items():
        for t in np.arange(plan.t0, plan.t_end + 0.5, 0.01):
            for key, value in _rates(_targets(plan.sample(t))).items():
                extremes.note(key, value, t, name, "all")
    return {"rates": {key: entry["all"] for key, entry in extremes.table.items()}}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    loop = sub.add_parser("closed-loop")
    loop.add_argument("scenario", help="an installation scenario of config/scenarios.yaml, or walk")
    loop.add_argument("--duration", type=float, default=34.0, help="[s] machine time")
    sub.add_parser("rates")
    args = parser.parse_args(argv)
    result = closed_loop(args.scenario, args.duration) if args.command == "closed-loop" else plan_rates()
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
