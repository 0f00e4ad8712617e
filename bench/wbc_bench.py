"""Whole-body controller benchmark: our control cycle against PlaCo on the same problem.

Two variants on the project's robot model with the 100 kg panel: (a) six stance feet,
(b) a tripod (three stance feet, three swing-foot tasks). Both implementations run the
same kinematic closed loop for CYCLES cycles: the end-effector and the trunk follow
sinusoidal targets around their initial poses, swing feet lift and lower, and each
cycle's accelerations are integrated (qd += qdd dt, q = q (+) qd dt). Timed per cycle:
state in -> command out (every level of our hierarchy included). The reference is
PlaCo's DynamicsSolver (C++, one weighted QP: it has no strict multi-level hierarchy),
run by bench/placo_reference.py in its own virtual environment (placo pins
pin==3.8.0), created here from bench/requirements-placo.lock on first use.

Prints a table with ours / PlaCo per variant, a backend table (daqp direct against the
qpsolvers backends, same problem), and writes bench/results/wbc.json.

    bash -c 'source scripts/bootstrap.sh && python bench/wbc_bench.py'
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin
from ament_index_python.packages import get_package_share_directory

from curtainbot_model.config import default_config_path, load_robot_config
from curtainbot_model.model_report import standing_base_height, standing_leg_configuration
from curtainbot_model.urdf_generator import conservative_joint_limits
from curtainbot_wbc.config import default_wbc_config_path, load_wbc_config
from curtainbot_wbc.controller import WbcTargets, WholeBodyController
from curtainbot_wbc.dynamics import RobotState
from curtainbot_wbc.plausibility import PlausibilityLimits
from curtainbot_wbc.tasks import FootTarget, FrameTarget

BENCH = Path(__file__).resolve().parent
PLACO_VENV = BENCH / ".venv-placo"
RESULTS = BENCH / "results" / "wbc.json"
DT = 0.002  # [s] the 500 Hz control period
ARM_POSTURE = {"arm_1": 0.0, "arm_2": 0.5, "arm_3": -1.0, "manip_1": 0.2, "manip_2": 0.0, "manip_3": 0.0}
TRAJECTORY = {
    "ee_amplitude": [0.05, 0.05, 0.05],
    "ee_frequency": 0.5,
    "trunk_amplitude": [0.03, 0.02, 0.02],
    "trunk_frequency": 0.25,
    "swing_height": 0.1,
    "swing_frequency": 1.0,
}
# Large, fast end-effector targets: torque and joint-limit rows become active, so the
# backend (not the unconstrained fast path) solves many levels. For the backend table.
SATURATING = {**TRAJECTORY, "ee_amplitude": [0.2, 0.15, 0.2], "ee_frequency": 1.0}
VARIANTS = {"six_feet": (), "tripod": (1, 3, 5)}  # swing legs (0-based): leg2, leg4, leg6


def _sine(amplitude, frequency: float, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    w = 2.0 * math.pi * frequency
    a = np.asarray(amplitude, dtype=float)
    return a * math.sin(w * t), a * w * math.cos(w * t), -a * w * w * math.sin(w * t)


def _lift(height: float, frequency: float, t: float) -> tuple[float, float, float]:
    w = 2.0 * math.pi * frequency
    return height * (1 - math.cos(w * t)) / 2, height * w * math.sin(w * t) / 2, height * w * w * math.cos(w * t) / 2


def initial_state(robot) -> RobotState:
    joints = {**standing_leg_configuration(robot), **ARM_POSTURE}
    return RobotState.at_rest(standing_base_height(robot), [joints[n] for n in robot.joint_names])


def run_ours(variant: str, cycles: int, backend: str = "daqp", trajectory: dict | None = None) -> dict:
    trajectory = TRAJECTORY if trajectory is None else trajectory
    robot = load_robot_config(default_config_path())
    config = load_wbc_config(default_wbc_config_path())
    # Synthetic targets beyond the plausibility limits (the saturating ones by far): the limits
    # open, so that every cycle solves; their checks still run (inf bounds), and are timed.
    config = dataclasses.replace(config, backend=backend, plausibility=PlausibilityLimits.unlimited())
    state = initial_state(robot)
    controller = WholeBodyController(robot, config, state.joint_positions.copy())
    dyn = controller.dynamics
    model = dyn.model
    q, v = (x.copy() for x in dyn.configuration(state))
    dyn.update(q, v)
    ee0, base0 = dyn.frame_placement(dyn.ee_frame).copy(), dyn.frame_placement(dyn.base_frame).copy()
    feet0 = [dyn.frame_placement(f).translation.copy() for f in dyn.foot_frames]
    swing = VARIANTS[variant]
    times, failed, ee_error, qp_levels = [], 0, 0.0, 0
    backend_solve = controller.solver.backend.solve

    def counting_solve(*args, **kwargs):  # counts the levels that needed the QP (an active inequality)
        nonlocal qp_levels
        qp_levels += 1
        return backend_solve(*args, **kwargs)

    controller.solver.backend.solve = counting_solve
    for k in range(cycles):
        t = k * DT
        p, dp, ddp = _sine(trajectory["ee_amplitude"], trajectory["ee_frequency"], t)
        ee = FrameTarget(ee0.translation + p, ee0.rotation, dp, np.zeros(3), ddp, np.zeros(3))
        p, dp, ddp = _sine(trajectory["trunk_amplitude"], trajectory["trunk_frequency"], t)
        trunk = FrameTarget(base0.translation + p, base0.rotation, dp, np.zeros(3), ddp, np.zeros(3))
        z, dz, ddz = _lift(trajectory["swing_height"], trajectory["swing_frequency"], t)
        feet = [
            FootTarget(True, feet0[i], np.zeros(3), np.zeros(3))
            if i not in swing
            else FootTarget(False, feet0[i] + [0.0, 0.0, z], np.array([0.0, 0.0, dz]), np.array([0.0, 0.0, ddz]))
            for i in range(len(feet0))
        ]
        targets = WbcTargets(trunk, ee, feet, robot.payload_max_mass)
        state = RobotState(
            q[:3].copy(), q[3:7].copy(), v[:3].copy(), v[3:6].copy(), q[dyn.q_index].copy(), v[dyn.v_index].copy()
        )
        started = time.perf_counter()
        command = controller.step(state, targets)
        times.append(time.perf_counter() - started)
        if command.fallback_active:
            failed += 1
            continue
        vdot = np.zeros(model.nv)
        vdot[:6] = command.base_acceleration
        vdot[dyn.v_index] = command.joint_accelerations
        v = v + vdot * DT
        q = pin.integrate(model, q, v * DT)
        ee_error = float(np.linalg.norm(dyn.frame_placement(dyn.ee_frame).translation - ee.position))
    return {
        "times_us": [1e6 * x for x in times],
        "failed_solves": failed,
        "final_ee_error_m": ee_error,
        "qp_levels": qp_levels,
    }


def scenario(variant: str, cycles: int) -> dict:
    robot = load_robot_config(default_config_path())
    config = load_wbc_config(default_wbc_config_path())
    urdf = Path(get_package_share_directory("curtainbot_model")) / "urdf" / "curtainbot.urdf"
    state = initial_state(robot)
    swing = VARIANTS[variant]
    gains = config.tasks
    return {
        "urdf": str(urdf),
        "dt": DT,
        "cycles": cycles,
        "variant": variant,
        "initial_joints": dict(zip(robot.joint_names, state.joint_positions.tolist())),
        "base_position": state.base_position.tolist(),
        "base_orientation_xyzw": state.base_orientation.tolist(),
        "stance_feet": [f"leg{i + 1}_foot" for i in range(6) if i not in swing],
        "swing_feet": [f"leg{i + 1}_foot" for i in swing],
        "friction_coefficient": config.friction_coefficient,
        "normal_force_min": config.normal_force_min,
        "normal_force_max": config.normal_force_max,
        "torque_limits": {name: effort for name, (effort, _) in conservative_joint_limits(robot).items()},
        "payload_mass": robot.payload_max_mass,
        "payload_com_in_ee": list(robot.payload_com_in_ee),
        "contact_damping": config.contact_damping,
        "gains": {
            "end_effector": {"kp": float(gains["end_effector"].kp[0]), "kd": float(gains["end_effector"].kd[0])},
            "trunk": {"kp": float(gains["trunk"].kp[0]), "kd": float(gains["trunk"].kd[0])},
            "swing": {"kp": float(gains["swing_feet"].kp[0]), "kd": float(gains["swing_feet"].kd[0])},
            "posture": {"kp": float(gains["posture"].kp[0]), "kd": float(gains["posture"].kd[0])},
        },
        # One weighted QP approximating our strict order: each level 100x the next.
        "weights": {"end_effector": 1000.0, "trunk": 10.0, "swing": 10.0, "posture": 0.01, "torque": 1e-6},
        "trajectory": TRAJECTORY,
    }


def ensure_placo_venv() -> Path:
    python = PLACO_VENV / "bin" / "python"
    lock = BENCH / "requirements-placo.lock"
    stamp = PLACO_VENV / ".lock-hash"
    digest = hashlib.sha256(lock.read_bytes()).hexdigest()
    if not python.exists() or not stamp.exists() or stamp.read_text() != digest:
        print(f"creating the PlaCo reference venv {PLACO_VENV} (one-off)", flush=True)
        subprocess.run(["python3", "-m", "venv", str(PLACO_VENV)], check=True)
        subprocess.run([str(python), "-m", "pip", "install", "--quiet", "-r", str(lock)], check=True)
        stamp.write_text(digest)
    return python


def run_placo(variant: str, cycles: int) -> dict:
    python = ensure_placo_venv()
    with tempfile.TemporaryDirectory() as folder:
        spec, out = Path(folder, "scenario.json"), Path(folder, "out.json")
        spec.write_text(json.dumps(scenario(variant, cycles)))
        subprocess.run([str(python), str(BENCH / "placo_reference.py"), str(spec), str(out)], check=True, timeout=1200)
        return json.loads(out.read_text())


def summarize(variant: str, implementation: str, run: dict) -> dict:
    times = np.asarray(run["times_us"])
    return {
        "variant": variant,
        "implementation": implementation,
        "median_us": float(np.median(times)),
        "p90_us": float(np.percentile(times, 90)),
        "p99_us": float(np.percentile(times, 99)),
        "max_us": float(times.max()),
        "cycles": int(times.size),
        "failed_solves": int(run["failed_solves"]),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=5000)
    parser.add_argument("--backend-cycles", type=int, default=1000, help="cycles per backend in the backend table")
    parser.add_argument("--no-placo", action="store_true", help="skip the reference (no venv is created)")
    args = parser.parse_args(argv)
    rows = []
    for variant in VARIANTS:
        rows.append(summarize(variant, "curtainbot_wbc (daqp)", run_ours(variant, args.cycles)))
        if not args.no_placo:
            placo = run_placo(variant, args.cycles)
            rows.append(summarize(variant, placo["implementation"], placo))
    backends = []
    for backend in ("daqp", "qpsolvers:daqp", "qpsolvers:quadprog", "qpsolvers:proxqp"):
        run = run_ours("tripod", args.backend_cycles, backend, SATURATING)
        row = summarize("tripod_saturating", f"curtainbot_wbc ({backend})", run)
        backends.append({**row, "qp_levels": run["qp_levels"]})

    header = f"{'variant':17s} {'implementation':32s} {'median':>8s} {'p90':>8s} {'p99':>8s} {'max':>8s} {'failed':>6s}"
    print(header + "   [us per control cycle]")
    for row in rows + backends:
        extra = f"  ({row['qp_levels']} levels through the QP)" if "qp_levels" in row else ""
        print(
            f"{row['variant']:17s} {row['implementation']:32s} {row['median_us']:8.0f} {row['p90_us']:8.0f} "
            f"{row['p99_us']:8.0f} {row['max_us']:8.0f} {row['failed_solves']:6d}{extra}"
        )
    ratios = {}
    for variant in VARIANTS:
        ours = next(r for r in rows if r["variant"] == variant and r["implementation"].startswith("curtainbot"))
        reference = [r for r in rows if r["variant"] == variant and not r["implementation"].startswith("curtainbot")]
        if reference:
            ratios[variant] = {k: ours[k] / reference[0][k] for k in ("median_us", "p99_us")}
            print(
                f"ours / {reference[0]['implementation']} ({variant}): median {ratios[variant]['median_us']:.2f}, "
                f"p99 {ratios[variant]['p99_us']:.2f}"
            )
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps({"results": rows, "backends": backends, "ratios": ratios}, indent=2) + "\n")
    print(f"written to {RESULTS}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
