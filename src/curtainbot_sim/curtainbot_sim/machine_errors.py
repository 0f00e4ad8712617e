"""A simulated machine that is not the controller's model: the errors of a welded, machined
and assembled hexapod, drawn once per run from a seed.

Applied to the MuJoCo spec compiled from the nominal URDF (the controller, the planner and
the estimator keep the nominal model):
- every link's length (the offset from its parent joint to its own) off by up to
  `link_length`, along the link;
- every link's mass off by up to `mass_fraction` (its inertia scaled with it), and the
  chassis' centre of mass moved by up to `chassis_com`;
- dry friction in every joint from its cylinders' seals (`cylinder_friction` [N] through the
  cylinder's moment arm at the start pose, MuJoCo's joint frictionloss).
Applied by the plant (`MujocoPlant`):
- every joint's zero off by up to `joint_zero_offset`: the transducer's length maps to a
  joint angle this far from the nominal one (a cylinder mount's position tolerance);
- transducer noise (`transducer_noise`, 1 sigma, white, on the measured extension). The
  10 um quantisation is the CAN database's, applied where the feedback is encoded.
Uniform distributions within the bounds (a tolerance band, not a normal law).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np


@dataclass(frozen=True)
class MachineErrorsConfig:
    enabled: bool = True
    seed: int = 23  # [-] numpy Generator seed: the run's machine
    link_length: float = 0.003  # [m] each link's length within +-this of the nominal
    joint_zero_offset: float = 0.0035  # [rad] 0.2 deg: each joint's zero within +-this
    mass_fraction: float = 0.10  # [-] each link's mass within +-this fraction
    chassis_com: float = 0.02  # [m] the chassis' centre of mass within this distance of the nominal
    cylinder_friction: float = 300.0  # [N] each cylinder's seal friction (dry), at most; drawn in [0.5, 1] x this
    transducer_noise: float = 3e-6  # [m] 1 sigma on each measured extension

    def validate(self) -> MachineErrorsConfig:
        for key in (
            "link_length",
            "joint_zero_offset",
            "mass_fraction",
            "chassis_com",
            "cylinder_friction",
            "transducer_noise",
        ):
            value = getattr(self, key)
            if not value >= 0.0:  # also NaN
                raise ValueError(f"machine_errors.{key} must not be negative, got {value}")
        if self.mass_fraction >= 1.0:
            raise ValueError(f"machine_errors.mass_fraction must be below 1, got {self.mass_fraction}")
        return self


@dataclass(frozen=True)
class MachineErrors:
    """The errors drawn for one run (kept on the machine for tests and judging, never for control)."""

    link_length: dict[str, float]  # [m] body -> its length's error
    mass: dict[str, float]  # [-] body -> mass scale
    chassis_com: np.ndarray  # [m] in base_link
    joint_zero_offset: np.ndarray  # [rad] per joint (the robot's joint order)
    joint_friction: np.ndarray  # [N m] per joint
    transducer_noise: float  # [m]

    @staticmethod
    def none(joint_count: int) -> MachineErrors:
        return MachineErrors({}, {}, np.zeros(3), np.zeros(joint_count), np.zeros(joint_count), 0.0)


MIN_LINK = 0.01  # [m] offsets shorter than this are not a link (a frame on its parent)


def draw_machine_errors(
    config: MachineErrorsConfig,
    spec: mujoco.MjSpec,
    joint_names: list[str],
    cylinder_joints: np.ndarray,
    cylinder_arms: np.ndarray,
) -> MachineErrors:
    """Draw the run's errors for the robot in `spec` (the compiled nominal URDF, base_link its
    root body). `cylinder_joints[k]` is the joint cylinder k drives, `cylinder_arms[k]` its
    moment arm [m] at the start pose."""
    config.validate()
    if not config.enabled:
        return MachineErrors.none(len(joint_names))
    rng = np.random.default_rng(config.seed)
    bodies = [b for b in spec.bodies if b.name and b.name != "world" and _under_base(b)]
    link_length = {}
    for body in bodies:
        if body.name != "base_link" and np.linalg.norm(body.pos) >= MIN_LINK:
            link_length[body.name] = float(rng.uniform(-config.link_length, config.link_length))
    mass = {b.name: float(rng.uniform(1.0 - config.mass_fraction, 1.0 + config.mass_fraction)) for b in bodies}
    direction = rng.standard_normal(3)
    chassis_com = direction / np.linalg.norm(direction) * config.chassis_com * rng.uniform() ** (1.0 / 3.0)
    zero_offset = rng.uniform(-config.joint_zero_offset, config.joint_zero_offset, len(joint_names))
    seal = config.cylinder_friction * rng.uniform(0.5, 1.0, len(cylinder_joints))
    friction = np.bincount(cylinder_joints, np.abs(cylinder_arms) * seal, len(joint_names))
    return MachineErrors(link_length, mass, chassis_com, zero_offset, friction, config.transducer_noise)


def apply_to_spec(errors: MachineErrors, spec: mujoco.MjSpec, joint_names: list[str]) -> None:
    """The geometric and inertial errors and the joints' friction, into the spec (before compiling)."""
    for name, error in errors.link_length.items():
        body = spec.body(name)
        offset = np.asarray(body.pos, dtype=float)
        body.pos = (offset * (1.0 + error / np.linalg.norm(offset))).tolist()
    for name, scale in errors.mass.items():
        body = spec.body(name)
        body.mass = body.mass * scale
        body.inertia = (np.asarray(body.inertia, dtype=float) * scale).tolist()
        full = np.asarray(body.fullinertia, dtype=float)
        if np.all(np.isfinite(full)):  # the URDF's full inertia (NaN: not given)
            body.fullinertia = (full * scale).tolist()
    base = spec.body("base_link")
    base.ipos = (np.asarray(base.ipos, dtype=float) + errors.chassis_com).tolist()
    for name, friction in zip(joint_names, errors.joint_friction, strict=True):
        spec.joint(name).frictionloss = float(friction)


def _under_base(body: mujoco.MjsBody) -> bool:
    while body is not None and body.name != "world":
        if body.name == "base_link":
            return True
        body = body.parent
    return False
