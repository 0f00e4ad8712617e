"""Workspace report of the robot model: reach, installation height, cylinder strokes and
the hydraulic torque reserve of the arm holding the panel, over the arm's joint space.

Until the closed-loop simulation lands this is the main job's work: it loads the
generated URDF in Pinocchio, stands the robot on its nominal footholds with the leg
inverse kinematics, sweeps the folding arm and the manipulator, and checks every cylinder
against its stroke and force limits with the 100 kg panel on ee_link.
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

from curtainbot_model.config import RobotConfig, default_config_path, load_robot_config
from curtainbot_model.cylinder_set import CylinderSet
from curtainbot_model.leg_kinematics import LegKinematics
from curtainbot_model.urdf_generator import build_urdf

STANDING_FOOT_IN_LEG = np.array([0.93, 0.0, -0.76])  # [m] nominal foothold in each leg frame
SWEPT_JOINTS = ("arm_1", "arm_2", "arm_3", "manip_1", "manip_2")
GRID_POINTS = 7


def build_model_with_payload(config: RobotConfig, payload_mass: float) -> pin.Model:
    """Floating-base Pinocchio model with a point-like panel rigidly held on ee_link."""
    model = pin.buildModelFromXML(build_urdf(config), pin.JointModelFreeFlyer())
    if payload_mass > 0.0:
        ee = model.frames[model.getFrameId("ee_link")]
        panel = pin.Inertia.FromBox(payload_mass, 0.05, 1.0, 1.0)  # a 1 m x 1 m panel, 5 cm thick
        panel_in_ee = pin.SE3(np.eye(3), np.asarray(config.payload_com_in_ee))
        model.appendBodyToJoint(ee.parentJoint, panel, ee.placement * panel_in_ee)
    return model


def standing_leg_configuration(config: RobotConfig) -> dict[str, float]:
    """Joint angles that put every foot on its nominal foothold (leg IK, limits checked)."""
    joints: dict[str, float] = {}
    for spec in config.legs:
        q_leg = LegKinematics(spec).inverse_in_leg(STANDING_FOOT_IN_LEG)
        joints.update(zip(spec.joint_names, q_leg.tolist()))
    return joints


def standing_base_height(config: RobotConfig) -> float:
    """base_link's height [m] with every foot on its nominal foothold on flat ground."""
    return -STANDING_FOOT_IN_LEG[2] - config.legs[0].mount_xyz[2] + config.legs[0].foot_radius


def sweep_arm(config: RobotConfig, payload_mass: float) -> dict:
    """Sweep the arm's joint space; return the report's figures."""
    model = build_model_with_payload(config, payload_mass)
    data = model.createData()
    cylinders = CylinderSet(config)
    names = config.joint_names
    index_q = {n: model.joints[model.getJointId(n)].idx_q for n in names}
    index_v = {n: model.joints[model.getJointId(n)].idx_v for n in names}
    legs = standing_leg_configuration(config)
    base_height = standing_base_height(config)
    q = pin.neutral(model)
    q[2] = base_height
    for name, value in legs.items():
        q[index_q[name]] = value
    ee_frame = model.getFrameId("ee_link")
    grids = [np.linspace(config.joint(n).lower, config.joint(n).upper, GRID_POINTS) for n in SWEPT_JOINTS]
    arm_joints = [n for n in names if not n.startswith("leg")]
    best_height, best_reach = -np.inf, -np.inf
    worst_utilization = dict.fromkeys(arm_joints, 0.0)
    min_stroke_margin = np.inf
    samples = 0
    for values in itertools.product(*grids):
        for name, value in zip(SWEPT_JOINTS, values):
            q[index_q[name]] = value
        pin.framesForwardKinematics(model, data, q)
        ee = data.oMf[ee_frame].translation
        best_height = max(best_height, float(ee[2]))
        best_reach = max(best_reach, float(ee[0]))
        # Static arm torques: exact for the arm joints whatever the feet do.
        gravity = pin.computeGeneralizedGravity(model, data, q)
        joint_q = np.array([q[index_q[n]] for n in names])
        tau_low, tau_high = cylinders.torque_limits(joint_q)
        for name in arm_joints:
            j = names.index(name)
            need = gravity[index_v[name]]
            capacity = tau_high[j] if need > 0 else -tau_low[j]
            worst_utilization[name] = max(worst_utilization[name], abs(need) / capacity)
        lengths = cylinders.lengths(joint_q)
        margin = np.minimum(lengths - cylinders.retracted_length, cylinders.extended_length - lengths)
        min_stroke_margin = min(min_stroke_margin, float(margin.min()))
        samples += 1
    return {
        "payload_mass_kg": payload_mass,
        "samples": samples,
        "total_mass_kg": config.total_mass(),
        "base_height_m": base_height,
        "standing_leg_angles_rad": {n: round(v, 6) for n, v in legs.items() if n.startswith("leg1")},
        "max_ee_height_m": best_height,
        "max_ee_forward_reach_m": best_reach,
        "min_stroke_margin_m": min_stroke_margin,
        "max_arm_torque_utilization": worst_utilization,
    }


def format_report(report: dict) -> str:
    rows = [
        f"model report: {report['samples']} arm configurations swept, panel {report['payload_mass_kg']:.0f} kg",
        f"  robot mass                       {report['total_mass_kg']:8.1f} kg",
        f"  standing base height             {report['base_height_m']:8.3f} m",
        f"  highest ee_link (paper: 3 m)     {report['max_ee_height_m']:8.3f} m",
        f"  farthest forward ee_link         {report['max_ee_forward_reach_m']:8.3f} m",
        f"  smallest stroke margin           {report['min_stroke_margin_m'] * 1000:8.1f} mm",
        "  worst static torque / hydraulic capacity, arm joints:",
    ]
    rows += [f"    {name:10s} {100 * value:6.1f} %" for name, value in report["max_arm_torque_utilization"].items()]
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Sweep the CurtainBot model and report reach and hydraulic margins.")
    parser.add_argument("--config", type=Path, default=None, help="robot.yaml (default: installed)")
    parser.add_argument("--payload", type=float, default=None, help="panel mass [kg] (default: the config's maximum)")
    parser.add_argument("--output", type=Path, default=None, help="write the report as JSON here")
    args = parser.parse_args(argv)
    config = load_robot_config(args.config or default_config_path())
    report = sweep_arm(config, config.payload_max_mass if args.payload is None else args.payload)
    print(format_report(report))
    if args.output is not None:
        args.output.parent.mkdir(parents=True, exist_ok=True)
        args.output.write_text(json.dumps(report, indent=2) + "\n")
        print(f"  written to {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
