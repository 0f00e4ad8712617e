"""PlaCo reference run for the whole-body controller benchmark.

Runs the benchmark scenario through PlaCo's task-space inverse dynamics solver (``placo.DynamicsSolver``) in a
kinematic closed loop and records the wall-clock time of every solve, so that the project's WBC can be compared
against an established C++ implementation on the same robot, tasks, gains and weights.

Each cycle k (t = k * dt): the state (q, qd) is written into PlaCo's robot, its kinematics are updated and the
dynamics problem is solved (accelerations, joint torques, contact forces); only this "state in -> solution out" part
is timed with ``time.perf_counter``. The state is then integrated outside the timed section exactly like PlaCo's
``RobotWrapper.integrate``: qd += qdd * dt, q = pinocchio.integrate(q, qd * dt).

PlaCo setup: free-floating base (``mask_fbase(False)``), unilateral point contacts on the stance feet (hard position
tasks holding each foot: acceleration = -kd_contact * v - dJ qd, as in the project's WBC), soft 6D frame tasks on
ee_link and base_link, soft position tasks on the swing feet, a soft joints (posture) task towards the initial
joints, a soft torque-minimization cost, and symmetric joint torque limits. PlaCo has only hard / soft priorities,
so the WBC's strict levels are approximated by the weights. The panel is added to the inertia of the joint carrying
ee_link (same 1 m x 1 m x 5 cm box as the project's model).

Must run in a virtual environment where PyPI ``placo`` is installed (it pins its own Pinocchio)::

    /tmp/placo-venv/bin/python bench/placo_reference.py SCENARIO.json OUTPUT.json

SCENARIO.json and OUTPUT.json are described in the benchmark's documentation; optional scenario keys read here in
addition: ``payload_com_in_ee`` (default [0.03, 0, 0] m), ``contact_damping`` (default 20 1/s) and
``weights.contact_forces`` (default: PlaCo's own, no force-minimization cost).
"""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import math
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
import placo

GRAVITY = 9.81
DEFAULT_PAYLOAD_COM_IN_EE = (0.03, 0.0, 0.0)  # [m] config/robot.yaml payload.com_in_ee
DEFAULT_CONTACT_DAMPING = 20.0  # [1/s] config/wbc.yaml contact_damping


def sine(amplitude: np.ndarray, frequency: float, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """amplitude * sin(2 pi f t) and its first two time derivatives."""
    w = 2.0 * math.pi * frequency
    return amplitude * math.sin(w * t), amplitude * w * math.cos(w * t), -amplitude * w * w * math.sin(w * t)


def lift(height: float, frequency: float, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vertical swing offset height * (1 - cos(2 pi f t)) / 2 and its first two time derivatives."""
    w = 2.0 * math.pi * frequency
    z = np.array([0.0, 0.0, 1.0])
    return (
        z * height * (1.0 - math.cos(w * t)) / 2.0,
        z * height * w * math.sin(w * t) / 2.0,
        z * height * w * w * math.cos(w * t) / 2.0,
    )


def add_payload(robot: placo.RobotWrapper, mass: float, com_in_ee: np.ndarray) -> None:
    """Rigidly attach a 1 m x 1 m x 5 cm panel of `mass` [kg] to the joint carrying ee_link."""
    model = robot.model  # a reference to PlaCo's Pinocchio model: edits are seen by the solver
    ee = model.frames[model.getFrameId("ee_link")]
    panel = pin.Inertia.FromBox(mass, 0.05, 1.0, 1.0)
    placement = ee.placement * pin.SE3(np.eye(3), com_in_ee)
    model.inertias[ee.parentJoint] = model.inertias[ee.parentJoint] + placement.act(panel)


def initial_configuration(robot: placo.RobotWrapper, scenario: dict) -> np.ndarray:
    """Pinocchio configuration of the scenario's initial state."""
    q = robot.state.q.copy()
    q[:3] = scenario["base_position"]
    q[3:7] = scenario["base_orientation_xyzw"]
    for name, angle in scenario["initial_joints"].items():
        q[robot.get_joint_offset(name)] = angle
    return q


def run(scenario: dict) -> dict:
    """Closed loop of the scenario with PlaCo's dynamics solver; returns the OUTPUT.json content."""
    dt, cycles = float(scenario["dt"]), int(scenario["cycles"])
    gains, weights, traj = scenario["gains"], scenario["weights"], scenario["trajectory"]
    payload = float(scenario.get("payload_mass", 0.0))
    mu = float(scenario["friction_coefficient"])

    robot = placo.RobotWrapper(scenario["urdf"])
    if payload > 0.0:
        add_payload(robot, payload, np.asarray(scenario.get("payload_com_in_ee", DEFAULT_PAYLOAD_COM_IN_EE), float))
    model = robot.model
    weight = pin.computeTotalMass(model) * GRAVITY

    q = initial_configuration(robot, scenario)
    qd = np.zeros(model.nv)
    robot.state.q, robot.state.qd = q, qd
    robot.update_kinematics()
    pose_ee0, pose_base0 = robot.get_T_world_frame("ee_link"), robot.get_T_world_frame("base_link")
    feet0 = {name: robot.get_T_world_frame(name)[:3, 3].copy() for name in scenario["stance_feet"]}
    feet0 |= {name: robot.get_T_world_frame(name)[:3, 3].copy() for name in scenario["swing_feet"]}

    solver = placo.DynamicsSolver(robot)
    solver.dt = dt
    solver.mask_fbase(False)
    solver.torque_cost = float(weights["torque"])
    solver.enable_torque_limits(True)
    for name, limit in scenario["torque_limits"].items():
        solver.set_torque_limit(name, float(limit))

    def frame_task(frame: str, pose: np.ndarray, key: str) -> placo.DynamicsFrameTask:
        task = solver.add_frame_task(frame, pose)
        task.configure(key, "soft", float(weights[key]), float(weights[key]))
        for sub in (task.position(), task.orientation()):
            sub.kp, sub.kd = float(gains[key]["kp"]), float(gains[key]["kd"])
        return task

    ee_task = frame_task("ee_link", pose_ee0, "end_effector")
    trunk_task = frame_task("base_link", pose_base0, "trunk")

    contact_damping = float(scenario.get("contact_damping", DEFAULT_CONTACT_DAMPING))
    contacts = []
    for name in scenario["stance_feet"]:
        hold = solver.add_position_task(name, feet0[name])
        hold.configure(f"{name}_contact", "hard", 0.0)
        hold.kp, hold.kd = 0.0, contact_damping
        contact = solver.add_unilateral_point_contact(hold)
        contact.mu = mu / math.sqrt(2.0)  # pyramid inscribed in the friction cone, as in the project's WBC
        if "contact_forces" in weights:
            contact.weight_forces = float(weights["contact_forces"])
        contacts.append(contact)

    swing_tasks = {}
    for name in scenario["swing_feet"]:
        task = solver.add_position_task(name, feet0[name])
        task.configure(f"{name}_swing", "soft", float(weights["swing"]))
        task.kp, task.kd = float(gains["swing"]["kp"]), float(gains["swing"]["kd"])
        swing_tasks[name] = task

    posture = solver.add_joints_task()
    posture.set_joints({name: float(angle) for name, angle in scenario["initial_joints"].items()})
    posture.configure("posture", "soft", float(weights["posture"]))
    posture.kp, posture.kd = float(gains["posture"]["kp"]), float(gains["posture"]["kd"])

    ee_amplitude, ee_frequency = np.asarray(traj["ee_amplitude"], float), float(traj["ee_frequency"])
    trunk_amplitude, trunk_frequency = np.asarray(traj["trunk_amplitude"], float), float(traj["trunk_frequency"])
    swing_height, swing_frequency = float(traj["swing_height"]), float(traj["swing_frequency"])
    ee_p0, trunk_p0 = pose_ee0[:3, 3].copy(), pose_base0[:3, 3].copy()

    def set_targets(t: float) -> None:
        for task, p0, amplitude, frequency in (
            (ee_task, ee_p0, ee_amplitude, ee_frequency),
            (trunk_task, trunk_p0, trunk_amplitude, trunk_frequency),
        ):
            p, v, a = sine(amplitude, frequency, t)
            position = task.position()
            position.target_world, position.dtarget_world, position.ddtarget_world = p0 + p, v, a
        for name, task in swing_tasks.items():
            p, v, a = lift(swing_height, swing_frequency, t)
            task.target_world, task.dtarget_world, task.ddtarget_world = feet0[name] + p, v, a

    times_us = np.zeros(cycles)
    force_errors = np.zeros(cycles)
    normal_min, normal_max = math.inf, -math.inf
    failed = 0
    max_ee_error = 0.0
    for k in range(cycles):
        set_targets(k * dt)
        start = time.perf_counter()
        robot.state.q, robot.state.qd = q, qd
        robot.update_kinematics()
        try:
            result = solver.solve(False)
            ok = result.success
        except RuntimeError:
            ok = False
        times_us[k] = (time.perf_counter() - start) * 1e6
        if ok:
            qdd, tau = result.qdd, result.tau
            forces = np.array([contact.wrench[:3] for contact in contacts])
            ok = bool(np.all(np.isfinite(qdd)) and np.all(np.isfinite(tau)) and np.all(np.isfinite(forces)))
        max_ee_error = max(max_ee_error, float(np.linalg.norm(ee_task.position().error)))
        if not ok:
            failed += 1
            force_errors[k] = math.nan
            qdd = np.zeros(model.nv)  # hold the velocity through a failed cycle
        else:
            force_errors[k] = abs(forces[:, 2].sum() - weight)
            normal_min, normal_max = min(normal_min, forces[:, 2].min()), max(normal_max, forces[:, 2].max())
        qd = qd + qdd * dt
        q = pin.integrate(model, q, qd * dt)

    robot.state.q, robot.state.qd = q, qd
    robot.update_kinematics()
    ee_target = ee_p0 + sine(ee_amplitude, ee_frequency, cycles * dt)[0]
    final_ee_error = float(np.linalg.norm(robot.get_T_world_frame("ee_link")[:3, 3] - ee_target))
    stance_drift = max(np.linalg.norm(robot.get_T_world_frame(n)[:3, 3] - feet0[n]) for n in scenario["stance_feet"])
    lift_now = lift(swing_height, swing_frequency, cycles * dt)[0]
    swing_error = max(
        (np.linalg.norm(robot.get_T_world_frame(n)[:3, 3] - feet0[n] - lift_now) for n in swing_tasks), default=0.0
    )

    version = importlib.metadata.version("placo")
    notes = (
        f"placo {version} (pinocchio {pin.__version__}) DynamicsSolver, solve(False) timed together with writing "
        "the state and robot.update_kinematics(); integration (qd += qdd dt, q = pin.integrate(q, qd dt)) done "
        "outside the timed section. Free-floating base (mask_fbase(False)). "
        f"Stance feet: add_unilateral_point_contact on hard position tasks (kp=0, kd={contact_damping:g}: foot "
        f"acceleration = -kd v - dJ qd), friction pyramid |fx|,|fy| <= mu' fz with mu' = mu/sqrt(2) = "
        f"{mu / math.sqrt(2.0):.4f} (inscribed in the cone, as the project's WBC). "
        "PlaCo's point contacts only impose fz >= 0: normal_force_min / normal_force_max are NOT enforced "
        f"(observed fz range [{normal_min:.1f}, {normal_max:.1f}] N). "
        "Tasks, all soft (PlaCo has no strict multi-level hierarchy, only hard/soft+weights): ee_link and base_link "
        "6D frame tasks (position and orientation with the same kp/kd/weight), swing-foot position tasks, joints "
        "(posture) task towards the initial joints; torque_cost = weights.torque; "
        + (
            f"contact-force cost weight_forces = {weights['contact_forces']:g}; "
            if "contact_forces" in weights
            else "no contact-force minimization cost; "
        )
        + "torque limits from the scenario via set_torque_limit + enable_torque_limits(True); joint position / "
        "velocity limits not enabled. "
        + (
            f"Panel of {payload:g} kg added to the inertia of the joint carrying ee_link (1 m x 1 m x 5 cm box at "
            f"{list(scenario.get('payload_com_in_ee', DEFAULT_PAYLOAD_COM_IN_EE))} m in ee_link); "
            if payload > 0.0
            else "no panel; "
        )
        + f"m g = {weight:.1f} N."
    )
    return {
        "implementation": f"placo {version}",
        "variant": scenario["variant"],
        "cycles": cycles,
        "failed_solves": failed,
        "times_us": times_us.tolist(),
        "final_ee_error_m": final_ee_error,
        "max_ee_error_m": max_ee_error,
        "final_stance_foot_drift_m": float(stance_drift),
        "final_swing_foot_error_m": float(swing_error),
        "mean_abs_contact_force_sum_error": float(np.nanmean(force_errors)) if failed < cycles else math.nan,
        "weight_n": weight,
        "notes": notes,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", type=Path, help="scenario JSON written by the benchmark")
    parser.add_argument("output", type=Path, help="where to write the result JSON")
    args = parser.parse_args()
    output = run(json.loads(args.scenario.read_text()))
    args.output.write_text(json.dumps(output, indent=1))
    times = np.asarray(output["times_us"])
    print(
        f"{output['implementation']} {output['variant']}: {output['cycles']} cycles, median "
        f"{np.median(times):.1f} us, p99 {np.percentile(times, 99):.1f} us, failed {output['failed_solves']}, "
        f"final ee error {output['final_ee_error_m'] * 1e3:.2f} mm, mean |sum fz - m g| "
        f"{output['mean_abs_contact_force_sum_error']:.1f} N"
    )


if __name__ == "__main__":
    main()
