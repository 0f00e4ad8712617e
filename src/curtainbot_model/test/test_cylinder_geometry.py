"""Every one of the 30 cylinder maps against first-principles geometry (pins placed by
Pinocchio's kinematics on the generated URDF, distances measured), virtual work by
finite differences, and the paper's eqs. 2-11 (with the errata the README documents)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from model_fixtures import full_configuration

from curtainbot_model.config import CylinderSpec, JointSpec, RobotConfig
from curtainbot_model.cylinder_geometry import CylinderGeometry
from curtainbot_model.exceptions import SingularConfigurationError, UnreachableError

CYLINDER_INDEX = st.integers(min_value=0, max_value=29)
UNIT = st.floats(min_value=0.0, max_value=1.0)


def _geometry(config: RobotConfig, index: int) -> CylinderGeometry:
    spec = config.cylinders[index]
    return CylinderGeometry(spec, config.joint(spec.joint))


def _theta(geometry: CylinderGeometry, fraction: float) -> float:
    return geometry.joint.lower + fraction * (geometry.joint.upper - geometry.joint.lower)


def _pins_in_joint_frame(joint: JointSpec, spec: CylinderSpec) -> tuple[np.ndarray, np.ndarray]:
    basis = joint.plane_basis()  # rows u, v, n
    return basis.T @ np.asarray(spec.parent_pin), basis.T @ np.asarray(spec.child_pin)


def measured_length(model: pin.Model, spec: CylinderSpec, joint: JointSpec, theta: float) -> float:
    """Place both pins with Pinocchio's forward kinematics and measure their distance."""
    parent_pin, child_pin = _pins_in_joint_frame(joint, spec)
    joint_id = model.getJointId(joint.name)
    data = model.createData()
    q = full_configuration(model, {joint.name: theta})
    pin.forwardKinematics(model, data, q)
    parent_frame = data.oMi[model.parents[joint_id]] * model.jointPlacements[joint_id]
    world_parent_pin = parent_frame.act(parent_pin)
    world_child_pin = data.oMi[joint_id].act(child_pin)
    return float(np.linalg.norm(world_child_pin - world_parent_pin))


@settings(max_examples=300, deadline=None)
@given(index=CYLINDER_INDEX, fraction=UNIT)
def test_length_matches_first_principles(
    pin_model: pin.Model, config: RobotConfig, index: int, fraction: float
) -> None:
    geometry = _geometry(config, index)
    theta = _theta(geometry, fraction)
    assert geometry.length(theta) == pytest.approx(
        measured_length(pin_model, geometry.spec, geometry.joint, theta), abs=1e-12
    )


@settings(max_examples=300, deadline=None)
@given(index=CYLINDER_INDEX, fraction=UNIT)
def test_inverse_of_length_is_identity(config: RobotConfig, index: int, fraction: float) -> None:
    geometry = _geometry(config, index)
    theta = _theta(geometry, fraction)
    assert geometry.joint_angle(geometry.length(theta)) == pytest.approx(theta, abs=1e-9)
    assert geometry.joint_angle_from_extension(geometry.extension(theta)) == pytest.approx(theta, abs=1e-9)
    assert 0.0 <= geometry.extension(theta) <= geometry.spec.stroke


@settings(max_examples=300, deadline=None)
@given(index=CYLINDER_INDEX, fraction=UNIT, force=st.floats(-1e5, 1e5), joint_speed=st.floats(-2.0, 2.0))
def test_velocity_and_torque_by_virtual_work(
    config: RobotConfig, index: int, fraction: float, force: float, joint_speed: float
) -> None:
    """dL/dtheta by central differences; torque = F dL/dtheta; both maps invert."""
    geometry = _geometry(config, index)
    theta = _theta(geometry, fraction)
    step = 1e-6
    numeric_arm = (geometry.length(theta + step) - geometry.length(theta - step)) / (2 * step)
    assert geometry.moment_arm(theta) == pytest.approx(numeric_arm, abs=1e-8)
    assert geometry.joint_torque(theta, force) == pytest.approx(force * numeric_arm, abs=1e-8 * max(1.0, abs(force)))
    assert geometry.cylinder_force(theta, geometry.joint_torque(theta, force)) == pytest.approx(force, abs=1e-6)
    rod_speed = geometry.cylinder_velocity(theta, joint_speed)
    assert rod_speed == pytest.approx(numeric_arm * joint_speed, abs=1e-8)
    assert geometry.joint_velocity(theta, rod_speed) == pytest.approx(joint_speed, abs=1e-9)


def test_torque_bounds_come_from_the_force_limits(config: RobotConfig) -> None:
    for index in range(30):
        geometry = _geometry(config, index)
        theta = _theta(geometry, 0.3)
        low, high = geometry.torque_bounds(theta)
        ends = sorted(
            [
                geometry.joint_torque(theta, geometry.spec.max_push_force),
                geometry.joint_torque(theta, -geometry.spec.max_pull_force),
            ]
        )
        assert (low, high) == pytest.approx(tuple(ends))
        assert low < 0 < high


def test_out_of_range_lengths_and_dead_centre_raise(config: RobotConfig) -> None:
    geometry = _geometry(config, 0)
    with pytest.raises(UnreachableError, match="geometric range"):
        geometry.joint_angle(geometry.parent_radius + geometry.child_radius + 0.01)
    dead_centre = -geometry.psi0  # pins aligned with the axis: zero moment arm
    with pytest.raises(SingularConfigurationError, match="dead centre"):
        geometry.cylinder_force(dead_centre, 100.0)
    bad_joint = dataclasses.replace(geometry.joint, lower=-3.0, upper=3.0)
    with pytest.raises(SingularConfigurationError, match="passes through dead centre"):
        CylinderGeometry(geometry.spec, bad_joint)


# The folding arm, eqs. 6-11 ----------------------------------------------------------
def _triangle(geometry: CylinderGeometry, theta: float) -> tuple[float, float, float, float]:
    """(l_AB, l_AC, angle BAC, l_BC) with A the joint, B the child pin, C the parent pin."""
    return geometry.child_radius, geometry.parent_radius, abs(geometry.psi0 + theta), float(geometry.length(theta))


@pytest.mark.parametrize("joint", ["arm_1", "arm_2", "arm_3"])
def test_paper_eqs_6_to_8_folding_arm_extension(config: RobotConfig, joint: str) -> None:
    geometry = next(_geometry(config, i) for i in range(30) if config.cylinders[i].joint == joint)
    l_ab, l_ac, angle_bac_0, l_bc_0 = _triangle(geometry, 0.0)
    for theta in np.linspace(geometry.joint.lower, geometry.joint.upper, 41):
        paper = math.sqrt(l_ab**2 + l_ac**2 - 2 * l_ab * l_ac * math.cos(theta + angle_bac_0)) - l_bc_0
        assert paper == pytest.approx(geometry.length(theta) - geometry.length(0.0), abs=1e-12)


@pytest.mark.parametrize("joint", ["arm_1", "arm_2", "arm_3"])
def test_paper_eqs_9_to_11_folding_arm_torque(config: RobotConfig, joint: str) -> None:
    geometry = next(_geometry(config, i) for i in range(30) if config.cylinders[i].joint == joint)
    force = 5.0e4
    for theta in np.linspace(geometry.joint.lower, geometry.joint.upper, 41):
        l_ab, l_ac, _, l_bc = _triangle(geometry, theta)
        angle_abc = math.acos((l_ab**2 + l_bc**2 - l_ac**2) / (2 * l_ab * l_bc))  # at the child pin B
        paper = math.sin(math.pi - angle_abc) * force * l_ab
        assert paper == pytest.approx(abs(geometry.joint_torque(theta, force)), rel=1e-10)


# The manipulator modules, eqs. 2-5 ---------------------------------------------------
def _module(config: RobotConfig, joint: str = "manip_1") -> dict[str, CylinderGeometry]:
    return {c.role: CylinderGeometry(c, config.joint(joint)) for c in config.cylinders if c.joint == joint}


def paper_kl_length(geometry: CylinderGeometry, theta4: float) -> float:
    """Eq. 3 as printed: l_K'L = sin(KOL - theta4) l_LO / sin(theta4/2 + KLO)."""
    l_lo, l_ok, angle_kol = geometry.parent_radius, geometry.child_radius, abs(geometry.psi0)
    l_kl = math.sqrt(l_lo**2 + l_ok**2 - 2 * l_lo * l_ok * math.cos(angle_kol))
    angle_klo = math.asin(l_ok * math.sin(angle_kol) / l_kl)  # sine rule in the original triangle
    return math.sin(angle_kol - theta4) * l_lo / math.sin(theta4 / 2 + angle_klo)


def paper_mr_length(geometry: CylinderGeometry, theta4: float) -> float:
    """Eq. 4 as printed: l_M'R = sin(MOR + theta4) l_RO / sin(MRO - theta4/2)."""
    l_ro, l_om, angle_mor = geometry.parent_radius, geometry.child_radius, abs(geometry.psi0)
    l_mr = math.sqrt(l_ro**2 + l_om**2 - 2 * l_ro * l_om * math.cos(angle_mor))
    angle_mro = math.asin(l_om * math.sin(angle_mor) / l_mr)
    return math.sin(angle_mor + theta4) * l_ro / math.sin(angle_mro - theta4 / 2)


def _isosceles(geometry: CylinderGeometry) -> CylinderGeometry:
    """The same cylinder with the child pin moved to the parent pin's radius (OK = OL)."""
    spec = geometry.spec
    scale = geometry.parent_radius / geometry.child_radius
    child = (spec.child_pin[0] * scale, spec.child_pin[1] * scale, spec.child_pin[2])
    return CylinderGeometry(dataclasses.replace(spec, child_pin=child), geometry.joint)


def test_module_p_and_q_equal_the_virtual_cylinder_and_oppose_kl(config: RobotConfig) -> None:
    module = _module(config)
    for theta in np.linspace(-0.45, 0.45, 31):
        assert module["p"].length(theta) == pytest.approx(module["q"].length(theta), abs=1e-15)
    assert module["kl"].moment_arm(0.2) < 0 < module["p"].moment_arm(0.2)  # opposite extension directions


@pytest.mark.parametrize("role", ["kl", "p"])
def test_paper_eqs_3_4_hold_for_an_isosceles_module(config: RobotConfig, role: str) -> None:
    geometry = _isosceles(_module(config)[role])
    formula = paper_kl_length if role == "kl" else paper_mr_length
    for theta in np.linspace(-0.45, 0.45, 31):
        assert formula(geometry, theta) == pytest.approx(geometry.length(theta), abs=1e-12)


@pytest.mark.parametrize("role", ["kl", "p"])
def test_erratum_eqs_3_4_fail_for_the_real_module(config: RobotConfig, role: str) -> None:
    """OK != OL on our module: the printed sine-rule form is off by decimetres, even at
    theta4 = 0 (it assumes angle OK'L = theta4/2 + angle KLO, true only when OK = OL)."""
    geometry = _module(config)[role]
    formula = paper_kl_length if role == "kl" else paper_mr_length
    errors = [abs(formula(geometry, t) - geometry.length(t)) for t in np.linspace(-0.45, 0.45, 31)]
    assert min(errors) > 0.1


def paper_module_torque(
    kl: CylinderGeometry, mr: CylinderGeometry, theta4: float, f4: float, f56: float, l_lo: float
) -> float:
    """Eq. 5 as printed, with the forces as tensions: T4 = sin(K'LO) F4 l_LO - sin(M'RO) (F5 + F6) l_LO."""

    def angle_at_base(g: CylinderGeometry) -> float:  # angle at the parent pin (L or R)
        a, b, length = g.parent_radius, g.child_radius, float(g.length(theta4))
        return math.acos((a**2 + length**2 - b**2) / (2 * a * length))

    return math.sin(angle_at_base(kl)) * f4 * l_lo - math.sin(angle_at_base(mr)) * f56 * l_lo


def test_paper_eq_5_module_torque(config: RobotConfig) -> None:
    """With tensions F4, F5, F6, eq. 5 equals the virtual-work torque (l_RO = l_LO here)."""
    module = _module(config)
    assert module["kl"].parent_radius == pytest.approx(module["p"].parent_radius)
    f4, f5, f6 = 3.0e4, 1.2e4, 1.2e4
    for theta in np.linspace(-0.45, 0.45, 31):
        ours = (
            module["kl"].joint_torque(theta, -f4)
            + module["p"].joint_torque(theta, -f5)
            + module["q"].joint_torque(theta, -f6)
        )
        paper = paper_module_torque(module["kl"], module["p"], theta, f4, f5 + f6, module["kl"].parent_radius)
        assert paper == pytest.approx(ours, rel=1e-10)


def test_erratum_eq_5_uses_l_lo_where_l_ro_belongs(config: RobotConfig) -> None:
    """Move the auxiliaries' base pin R to another radius: eq. 5 as printed goes wrong,
    and is right again with l_RO in its second term."""
    module = _module(config)
    spec = module["p"].spec
    moved = dataclasses.replace(
        spec, parent_pin=(spec.parent_pin[0] * 0.8, spec.parent_pin[1] * 0.8, spec.parent_pin[2])
    )
    mr = CylinderGeometry(moved, module["p"].joint)
    kl = module["kl"]
    f4, f56 = 3.0e4, 2.4e4
    theta = 0.2
    ours = kl.joint_torque(theta, -f4) + mr.joint_torque(theta, -f56)
    printed = paper_module_torque(kl, mr, theta, f4, f56, kl.parent_radius)
    assert abs(printed - ours) > 0.05 * abs(ours)

    def corrected() -> float:
        a, b, length = mr.parent_radius, mr.child_radius, float(mr.length(theta))
        angle_mro = math.acos((a**2 + length**2 - b**2) / (2 * a * length))
        return (
            paper_module_torque(kl, mr, theta, f4, 0.0, kl.parent_radius) - math.sin(angle_mro) * f56 * mr.parent_radius
        )

    assert corrected() == pytest.approx(ours, rel=1e-10)
