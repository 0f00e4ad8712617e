"""Typed robot configuration loaded from config/robot.yaml, validated on load.

The YAML is the single source of truth; everything else (URDF, kinematics, cylinder
maps, the WBC's limits, the driver's mapping) is derived from the `RobotConfig` built
here. Templates in the YAML (one leg, one manipulator module) are expanded to all six
legs and all three modules so that the file never repeats a number.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from curtainbot_model.exceptions import ConfigError

LEG_COUNT = 6
LEG_JOINT_KINDS = ("coxa", "femur", "tibia")
MANIP_CYLINDER_ROLES = ("kl", "p", "q")
Vector3 = tuple[float, float, float]


@dataclass(frozen=True)
class JointSpec:
    """One actuated revolute joint. `origin_*` place the joint frame in the parent link."""

    name: str
    parent_link: str
    child_link: str
    origin_xyz: Vector3  # [m] in the parent link
    origin_rpy: Vector3  # [rad] in the parent link
    axis: Vector3  # unit vector in the joint frame
    lower: float  # [rad]
    upper: float  # [rad]

    def plane_basis(self) -> np.ndarray:
        """Rows u, v, n of the joint-plane frame in which cylinder pins are given.

        n is the axis, u the child link's +x (or +z when the axis is x), v = n x u, so
        that a positive joint angle turns u towards v.
        """
        n = np.asarray(self.axis, dtype=float)
        reference = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
        u = reference - n * float(n @ reference)
        u /= np.linalg.norm(u)
        return np.vstack([u, np.cross(n, u), n])


@dataclass(frozen=True)
class LinkSpec:
    """Inertia of one link as a solid cylinder (or box, for the chassis)."""

    name: str
    mass: float  # [kg]
    com: Vector3  # [m] in the link frame
    inertia: tuple[float, float, float, float, float, float]  # ixx, ixy, ixz, iyy, iyz, izz [kg m^2]


@dataclass(frozen=True)
class LegSpec:
    """One leg: its mounting transform on base_link and the D-H link lengths (paper eq. 18)."""

    name: str  # leg1 .. leg6
    mount_xyz: Vector3  # [m] coxa axis in base_link
    mount_yaw: float  # [rad] leg's outward direction about base_link z
    coxa_length: float  # a1 [m]
    femur_length: float  # a2 [m]
    tibia_length: float  # a3 [m]
    foot_radius: float  # [m]
    joint_names: tuple[str, str, str]
    lower: Vector3  # [rad] coxa, femur, tibia
    upper: Vector3  # [rad]

    @property
    def foot_frame(self) -> str:
        return f"{self.name}_foot"


@dataclass(frozen=True)
class CylinderSpec:
    """One hydraulic cylinder acting across one revolute joint."""

    name: str
    joint: str
    role: str  # "single" for a joint's only cylinder; "kl", "p", "q" in a manipulator module
    parent_pin: Vector3  # [m] joint-plane coordinates (u, v, w), fixed to the parent link
    child_pin: Vector3  # [m] joint-plane coordinates at joint angle 0, turning with the joint
    bore_diameter: float  # [m]
    rod_diameter: float  # [m]
    retracted_length: float  # [m] pin-to-pin, fully retracted
    stroke: float  # [m]
    max_velocity: float  # [m/s] flow-limited rod speed
    supply_pressure: float  # [Pa]
    return_pressure: float  # [Pa]

    @property
    def extended_length(self) -> float:
        """Pin-to-pin length fully extended [m]."""
        return self.retracted_length + self.stroke

    @property
    def cap_area(self) -> float:
        """Piston area on the cap side, chamber A [m^2]."""
        return math.pi * self.bore_diameter**2 / 4.0

    @property
    def annulus_area(self) -> float:
        """Annulus area on the rod side, chamber B [m^2]."""
        return math.pi * (self.bore_diameter**2 - self.rod_diameter**2) / 4.0

    @property
    def max_push_force(self) -> float:
        """Largest extending force: supply on A, return on B [N]."""
        return self.supply_pressure * self.cap_area - self.return_pressure * self.annulus_area

    @property
    def max_pull_force(self) -> float:
        """Largest retracting force magnitude: supply on B, return on A [N]."""
        return self.supply_pressure * self.annulus_area - self.return_pressure * self.cap_area


@dataclass(frozen=True)
class RobotConfig:
    """The whole robot, derived from the YAML. Joint and cylinder order are canonical."""

    source: Path
    gravity: float
    base: LinkSpec
    base_size: Vector3
    legs: tuple[LegSpec, ...]
    joints: tuple[JointSpec, ...]  # 24, in canonical order
    links: tuple[LinkSpec, ...]  # every moving link, in joint order
    fixed_frames: tuple[tuple[str, str, Vector3], ...]  # (frame, parent link, xyz)
    cylinders: tuple[CylinderSpec, ...]  # 30, in canonical order
    arm_mount_xyz: Vector3
    link_radius: dict[str, float]
    payload_max_mass: float
    payload_com_in_ee: Vector3
    cushion: float  # [m]

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    @property
    def cylinder_names(self) -> tuple[str, ...]:
        return tuple(c.name for c in self.cylinders)

    def joint(self, name: str) -> JointSpec:
        for joint in self.joints:
            if joint.name == name:
                return joint
        raise KeyError(f"no joint {name!r}; joints are {', '.join(self.joint_names)}")

    def total_mass(self) -> float:
        """Mass of the robot without payload [kg]."""
        return self.base.mass + sum(link.mass for link in self.links)


def _cylinder_link_inertia(name: str, mass: float, length: float, radius: float, axis: np.ndarray) -> LinkSpec:
    """Solid cylinder of `length` along unit `axis` from the link origin."""
    axial = 0.5 * mass * radius**2
    transverse = mass * (3.0 * radius**2 + length**2) / 12.0
    inertia = transverse * np.eye(3) + (axial - transverse) * np.outer(axis, axis)
    com = tuple(float(x) for x in 0.5 * length * axis)
    return LinkSpec(
        name,
        mass,
        com,  # type: ignore[arg-type]
        (inertia[0, 0], inertia[0, 1], inertia[0, 2], inertia[1, 1], inertia[1, 2], inertia[2, 2]),
    )


def _require(mapping: dict[str, Any], key: str, where: str) -> Any:
    if not isinstance(mapping, dict) or key not in mapping:
        raise ConfigError(f"{where}: missing key {key!r}")
    return mapping[key]


def _vector(value: Any, where: str) -> Vector3:
    try:
        vec = tuple(float(x) for x in value)
    except (TypeError, ValueError) as error:
        raise ConfigError(f"{where}: expected three numbers, got {value!r}") from error
    if len(vec) != 3 or not all(math.isfinite(x) for x in vec):
        raise ConfigError(f"{where}: expected three finite numbers, got {value!r}")
    return vec  # type: ignore[return-value]


def _positive(value: Any, where: str) -> float:
    number = float(value)
    if not math.isfinite(number) or number <= 0.0:
        raise ConfigError(f"{where}: must be a positive finite number, got {value!r}")
    return number


def _limits(entry: dict[str, Any], where: str) -> tuple[float, float]:
    lower, upper = float(_require(entry, "lower", where)), float(_require(entry, "upper", where))
    if not lower < upper:
        raise ConfigError(f"{where}: lower limit {lower} must be below upper limit {upper}")
    return lower, upper


def _cylinder(name: str, joint: str, role: str, entry: dict[str, Any], hydraulics: dict[str, Any]) -> CylinderSpec:
    where = f"cylinders.{name}"
    spec = CylinderSpec(
        name=name,
        joint=joint,
        role=role,
        parent_pin=_vector(_require(entry, "parent_pin", where), f"{where}.parent_pin"),
        child_pin=_vector(_require(entry, "child_pin", where), f"{where}.child_pin"),
        bore_diameter=_positive(_require(entry, "bore_diameter", where), f"{where}.bore_diameter"),
        rod_diameter=_positive(_require(entry, "rod_diameter", where), f"{where}.rod_diameter"),
        retracted_length=_positive(_require(entry, "retracted_length", where), f"{where}.retracted_length"),
        stroke=_positive(_require(entry, "stroke", where), f"{where}.stroke"),
        max_velocity=_positive(_require(entry, "max_velocity", where), f"{where}.max_velocity"),
        supply_pressure=_positive(_require(hydraulics, "supply_pressure", "hydraulics"), "hydraulics.supply_pressure"),
        return_pressure=float(_require(hydraulics, "return_pressure", "hydraulics")),
    )
    if spec.rod_diameter >= spec.bore_diameter:
        raise ConfigError(f"{where}: rod_diameter must be smaller than bore_diameter")
    if spec.max_pull_force <= 0.0:
        raise ConfigError(f"{where}: return pressure too high, the cylinder cannot pull")
    return spec


def _build_legs(raw: dict[str, Any]) -> tuple[tuple[LegSpec, ...], list[JointSpec], list[LinkSpec], list]:
    legs_raw = _require(raw, "legs", "robot")
    azimuths = [float(x) for x in _require(legs_raw, "mount_azimuths", "legs")]
    if len(azimuths) != LEG_COUNT:
        raise ConfigError(f"legs.mount_azimuths: expected {LEG_COUNT} angles, got {len(azimuths)}")
    radius = _positive(_require(legs_raw, "mount_radius", "legs"), "legs.mount_radius")
    height = float(_require(legs_raw, "mount_height", "legs"))
    lengths = {k: _positive(_require(legs_raw, f"{k}_length", "legs"), f"legs.{k}_length") for k in LEG_JOINT_KINDS}
    masses = {k: _positive(_require(legs_raw, f"{k}_mass", "legs"), f"legs.{k}_mass") for k in LEG_JOINT_KINDS}
    link_radius = _positive(_require(legs_raw, "link_radius", "legs"), "legs.link_radius")
    foot_radius = _positive(_require(legs_raw, "foot_radius", "legs"), "legs.foot_radius")
    joint_limits = _require(legs_raw, "joints", "legs")
    limits = {k: _limits(_require(joint_limits, k, "legs.joints"), f"legs.joints.{k}") for k in LEG_JOINT_KINDS}
    x_axis = np.array([1.0, 0.0, 0.0])
    legs, joints, links, fixed = [], [], [], []
    for index, yaw in enumerate(azimuths, start=1):
        name = f"leg{index}"
        mount = (radius * math.cos(yaw), radius * math.sin(yaw), height)
        joint_names = tuple(f"{name}_{k}" for k in LEG_JOINT_KINDS)
        legs.append(
            LegSpec(
                name=name,
                mount_xyz=mount,
                mount_yaw=yaw,
                coxa_length=lengths["coxa"],
                femur_length=lengths["femur"],
                tibia_length=lengths["tibia"],
                foot_radius=foot_radius,
                joint_names=joint_names,  # type: ignore[arg-type]
                lower=tuple(limits[k][0] for k in LEG_JOINT_KINDS),  # type: ignore[arg-type]
                upper=tuple(limits[k][1] for k in LEG_JOINT_KINDS),  # type: ignore[arg-type]
            )
        )
        parent, origin, rpy = "base_link", mount, (0.0, 0.0, yaw)
        # D-H: the coxa turns about the vertical; femur and tibia about the coxa's -y,
        # so that positive angles raise the link (paper eq. 14-16, alpha1 = 90 deg).
        axes = {"coxa": (0.0, 0.0, 1.0), "femur": (0.0, -1.0, 0.0), "tibia": (0.0, -1.0, 0.0)}
        for kind in LEG_JOINT_KINDS:
            child = f"{name}_{kind}_link"
            joints.append(JointSpec(f"{name}_{kind}", parent, child, origin, rpy, axes[kind], *limits[kind]))
            links.append(_cylinder_link_inertia(child, masses[kind], lengths[kind], link_radius, x_axis))
            parent, origin, rpy = child, (lengths[kind], 0.0, 0.0), (0.0, 0.0, 0.0)
        fixed.append((f"{name}_foot", parent, origin))
    return tuple(legs), joints, links, fixed


def _build_arm(raw: dict[str, Any]) -> tuple[list[JointSpec], list[LinkSpec], list, Vector3, float]:
    arm_raw = _require(raw, "arm", "robot")
    mount = _vector(_require(arm_raw, "mount_xyz", "arm"), "arm.mount_xyz")
    link_radius = _positive(_require(arm_raw, "link_radius", "arm"), "arm.link_radius")
    chain = _require(arm_raw, "chain", "arm")
    expected = ("arm_1", "arm_2", "arm_3", "manip_1", "manip_2", "manip_3")
    names = tuple(str(_require(e, "joint", "arm.chain")) for e in chain)
    if names != expected:
        raise ConfigError(f"arm.chain: joints must be {', '.join(expected)} in order, got {', '.join(names)}")
    joints, links = [], []
    parent = "base_link"
    for position, entry in enumerate(chain):
        where = f"arm.chain[{position}]"
        axis = np.asarray(_vector(_require(entry, "axis", where), f"{where}.axis"))
        if abs(np.linalg.norm(axis) - 1.0) > 1e-9:
            raise ConfigError(f"{where}.axis: must be a unit vector, got {axis.tolist()}")
        origin = _vector(_require(entry, "origin", where), f"{where}.origin")
        if position == 0:
            origin = tuple(m + o for m, o in zip(mount, origin))  # type: ignore[assignment]
        child = str(_require(entry, "link", where))
        lower, upper = _limits(entry, where)
        joints.append(JointSpec(str(entry["joint"]), parent, child, origin, (0.0, 0.0, 0.0), tuple(axis), lower, upper))
        link_axis = np.asarray(_vector(_require(entry, "link_axis", where), f"{where}.link_axis"))
        length = _positive(_require(entry, "length", where), f"{where}.length")
        mass = _positive(_require(entry, "mass", where), f"{where}.mass")
        links.append(_cylinder_link_inertia(child, mass, length, link_radius, link_axis / np.linalg.norm(link_axis)))
        parent = child
    ee = _vector(_require(arm_raw, "ee_origin", "arm"), "arm.ee_origin")
    return joints, links, [("ee_link", parent, ee)], mount, link_radius


def _build_cylinders(raw: dict[str, Any]) -> tuple[CylinderSpec, ...]:
    hydraulics = _require(raw, "hydraulics", "robot")
    templates = _require(raw, "cylinders", "robot")
    leg_templates = _require(templates, "leg", "cylinders")
    arm_templates = _require(templates, "arm", "cylinders")
    module = _require(templates, "manip_module", "cylinders")
    cylinders = []
    for index in range(1, LEG_COUNT + 1):
        for kind in LEG_JOINT_KINDS:
            joint = f"leg{index}_{kind}"
            entry = _require(leg_templates, kind, "cylinders.leg")
            cylinders.append(_cylinder(f"{joint}_cyl", joint, "single", entry, hydraulics))
    for joint in ("arm_1", "arm_2", "arm_3"):
        cylinders.append(
            _cylinder(f"{joint}_cyl", joint, "single", _require(arm_templates, joint, "cylinders.arm"), hydraulics)
        )
    for joint in ("manip_1", "manip_2", "manip_3"):
        for role in MANIP_CYLINDER_ROLES:
            entry = _require(module, role, "cylinders.manip_module")
            cylinders.append(_cylinder(f"{joint}_{role}", joint, role, entry, hydraulics))
    return tuple(cylinders)


def parse_robot_config(raw: dict[str, Any], source: Path) -> RobotConfig:
    """Build and validate a `RobotConfig` from the YAML's parsed content."""
    if not isinstance(raw, dict):
        raise ConfigError(f"{source}: expected a mapping at the top level")
    if raw.get("schema_version") != 1:
        raise ConfigError(f"{source}: schema_version must be 1, got {raw.get('schema_version')!r}")
    base_raw = _require(raw, "base", "robot")
    size = _vector(_require(base_raw, "size", "base"), "base.size")
    base_mass = _positive(_require(base_raw, "mass", "base"), "base.mass")
    sx, sy, sz = size
    base = LinkSpec(
        "base_link",
        base_mass,
        (0.0, 0.0, 0.0),
        (
            base_mass * (sy**2 + sz**2) / 12,
            0.0,
            0.0,
            base_mass * (sx**2 + sz**2) / 12,
            0.0,
            base_mass * (sx**2 + sy**2) / 12,
        ),
    )
    legs, leg_joints, leg_links, leg_frames = _build_legs(raw)
    arm_joints, arm_links, arm_frames, arm_mount, arm_radius = _build_arm(raw)
    payload = _require(raw, "payload", "robot")
    config = RobotConfig(
        source=source,
        gravity=_positive(_require(raw, "gravity", "robot"), "gravity"),
        base=base,
        base_size=size,
        legs=legs,
        joints=tuple(leg_joints + arm_joints),
        links=tuple(leg_links + arm_links),
        fixed_frames=tuple(leg_frames + arm_frames),
        cylinders=_build_cylinders(raw),
        arm_mount_xyz=arm_mount,
        link_radius={"leg": float(raw["legs"]["link_radius"]), "arm": arm_radius},
        payload_max_mass=_positive(_require(payload, "max_mass", "payload"), "payload.max_mass"),
        payload_com_in_ee=_vector(_require(payload, "com_in_ee", "payload"), "payload.com_in_ee"),
        cushion=float(_require(_require(raw, "hydraulics", "robot"), "cushion", "hydraulics")),
    )
    _check_strokes_cover_joint_limits(config)
    return config


def _check_strokes_cover_joint_limits(config: RobotConfig) -> None:
    """Every joint's range must map inside each of its cylinders' strokes, with the cushion."""
    from curtainbot_model.cylinder_geometry import CylinderGeometry

    for spec in config.cylinders:
        joint = config.joint(spec.joint)
        geometry = CylinderGeometry(spec, joint)
        low, high = geometry.length_range(joint.lower, joint.upper)
        if low < spec.retracted_length + config.cushion - 1e-9 or high > spec.extended_length - config.cushion + 1e-9:
            raise ConfigError(
                f"cylinders.{spec.name}: joint {joint.name} range [{joint.lower}, {joint.upper}] rad needs lengths "
                f"[{low:.4f}, {high:.4f}] m, outside the stroke [{spec.retracted_length:.4f}, "
                f"{spec.extended_length:.4f}] m less the {config.cushion} m cushion"
            )


def load_robot_config(path: str | Path) -> RobotConfig:
    """Read, expand and validate config/robot.yaml (or another file of the same schema)."""
    source = Path(path)
    try:
        raw = yaml.safe_load(source.read_text())
    except (OSError, yaml.YAMLError) as error:
        raise ConfigError(f"{source}: cannot read robot config: {error}") from error
    return parse_robot_config(raw, source)


def default_config_path() -> Path:
    """config/robot.yaml as installed (share/curtainbot_model/config) or in the source tree."""
    source_tree = Path(__file__).resolve().parents[3] / "config" / "robot.yaml"
    if source_tree.is_file():
        return source_tree
    try:
        from ament_index_python.packages import get_package_share_directory
    except ImportError as error:
        raise ConfigError("robot.yaml not found: no source tree and no ament index") from error
    return Path(get_package_share_directory("curtainbot_model")) / "config" / "robot.yaml"
