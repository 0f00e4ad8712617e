# CurtainBot robot model: the one source of truth for geometry, inertia, limits and the
# 30 hydraulic cylinders. The URDF (src/curtainbot_model/urdf/curtainbot.urdf) is
# generated from this file: `generate_urdf config/robot.yaml > .../curtainbot.urdf`;
# a test fails when the two disagree.
#
# SI units throughout: m, kg, kg m^2, rad, rad/s, m/s, Pa, N. Frames follow REP 103:
# base_link x forward, y left, z up.
#
# Numbers from the paper: the 2.3 m folding serial-parallel manipulator (arm_2 pivot to
# ee_link, fully stretched), 3 m installation height, the folding arm's 950 x 230 x 1010 mm
# envelope, 80-100 kg end-effector load, 300 kg chassis payload, three manipulator modules
# of one design in series, the manipulator's 150 degree vertical range, 30 cylinders.
# Every other number is a plausible choice of ours (marked "chosen"), made for a ~1.3 t
# hydraulic machine.

schema_version: 1

gravity: 9.81  # [m/s^2]

base:
  # Chassis with the hydraulic power unit (chosen). Box inertia from the dimensions.
  mass: 700.0            # [kg] chosen
  size: [1.30, 1.10, 0.40]  # [m] x, y, z extent, centred on base_link (chosen)
  payload_capacity: 300.0  # [kg] paper: chassis payload

legs:
  # Six identical legs on a regular hexagon (the paper's symmetric polygonal chassis).
  # Leg 1 is front-right, numbered counter-clockwise seen from above (design card).
  mount_radius: 0.65     # [m] chosen: hexagon circumradius, base_link origin to coxa axis
  mount_height: 0.0      # [m] chosen: coxa joints in base_link's xy plane
  mount_azimuths: [-0.5236, 0.5236, 1.5708, 2.6180, -2.6180, -1.5708]  # [rad] leg1..leg6
  # Paper eq. 13-18 D-H link lengths (chosen values): a1 coxa, a2 femur, a3 tibia.
  coxa_length: 0.25      # [m] a1
  femur_length: 0.70     # [m] a2
  tibia_length: 1.00     # [m] a3
  coxa_mass: 12.0        # [kg] chosen
  femur_mass: 28.0       # [kg] chosen
  tibia_mass: 18.0       # [kg] chosen
  link_radius: 0.06      # [m] chosen, for the links' cylinder inertia
  foot_radius: 0.08      # [m] chosen, contact sphere radius at leg<i>_foot
  # Joint limits (chosen). Femur and tibia follow the paper's D-H signs: theta2 > 0
  # raises the femur, theta3 < 0 folds the tibia down.
  joints:
    coxa:  {lower: -0.60, upper: 0.60}   # [rad]
    femur: {lower: -0.70, upper: 0.90}   # [rad]
    tibia: {lower: -2.40, upper: -0.60}  # [rad]

arm:
  # The folding arm (arm_1..3) and the serial-parallel manipulator (manip_1..3) as one
  # serial chain mounted on base_link. Joint axes are in the parent link's frame; each
  # link extends along its own +x. arm_1 slews (the base platform), arm_2 and arm_3 fold
  # the two support arms. The manipulator is "three modules connected in series", each a
  # revolute "steering joint" of the same KL + P/Q design (paper Sec. III-A, Fig. 3,
  # analysed once for all three). The paper names no module axes; ours (chosen) give the
  # panel a full orientation, pitch - yaw - roll, the paper's "rotational and pitch
  # adjustments of the robotic arm and its end-effector":
  #   manip_1 pitches (about -y, like arm_2 / arm_3): with the jib the vertical range;
  #   manip_2 yaws (about its parent's z): ee_link's x leaves arm_1's slew plane, so a
  #     vertical panel stays square to a facade while the trunk walks along it (arm_1
  #     and manip_2 turn against each other);
  #   manip_3 rolls the suction frame about ee_link's x.
  # All three turn +-0.90 rad (the one module's range, see manip_module below). The
  # paper's 150 degree vertical range is covered by the jib and the pitch module together
  # (arm_3 + manip_1: -2.80 .. 0.90 rad about the boom).
  mount_xyz: [0.35, 0.0, 0.20]   # [m] arm_1 axis on the chassis top (chosen)
  chain:
    - {joint: arm_1, axis: [0, 0, 1], origin: [0.0, 0.0, 0.0], link: arm_turret_link,
       length: 0.25, link_axis: [0, 0, 1], mass: 45.0, lower: -1.00, upper: 1.00}
    - {joint: arm_2, axis: [0, -1, 0], origin: [0.0, 0.0, 0.25], link: arm_boom_link,
       length: 0.75, link_axis: [1, 0, 0], mass: 55.0, lower: -0.35, upper: 1.40}
    - {joint: arm_3, axis: [0, -1, 0], origin: [0.75, 0.0, 0.0], link: arm_jib_link,
       length: 0.65, link_axis: [1, 0, 0], mass: 40.0, lower: -1.90, upper: 0.00}
    - {joint: manip_1, axis: [0, -1, 0], origin: [0.65, 0.0, 0.0], link: manip_1_link,
       length: 0.30, link_axis: [1, 0, 0], mass: 18.0, lower: -0.90, upper: 0.90}
    - {joint: manip_2, axis: [0, 0, 1], origin: [0.30, 0.0, 0.0], link: manip_2_link,
       length: 0.30, link_axis: [1, 0, 0], mass: 15.0, lower: -0.90, upper: 0.90}
    - {joint: manip_3, axis: [1, 0, 0], origin: [0.30, 0.0, 0.0], link: manip_3_link,
       length: 0.30, link_axis: [1, 0, 0], mass: 25.0, lower: -0.90, upper: 0.90}
  # ee_link: the suction-cup face, x along the cup's outward normal (chosen).
  ee_origin: [0.30, 0.0, 0.0]    # [m] in manip_3_link
  link_radius: 0.07              # [m] chosen, for the links' cylinder inertia

payload:
  # The curtain-wall panel held on ee_link (not part of the URDF; the WBC adds it).
  max_mass: 100.0                # [kg] paper: 80-100 kg end-effector load
  com_in_ee: [0.03, 0.0, 0.0]    # [m] panel centre of mass in ee_link (chosen)

hydraulics:
  supply_pressure: 21.0e6        # [Pa] chosen: 210 bar power unit
  return_pressure: 0.5e6         # [Pa] chosen: tank line back-pressure
  cushion: 0.010                 # [m] stroke kept free at each end of the joint range

# Cylinder templates. Pins are given in joint-plane coordinates [u, v, w] [m] of the
# joint they drive: w along the joint axis n, u along the child link's +x (its +z for
# a joint whose axis is x, such as manip_3), and v = n x u, so that a positive joint
# angle turns u towards v (for the pitch joints, n = -y: v = +z; for manip_2, n = +z:
# u = +x, v = +y; for manip_3, n = +x: u = +z, v = -y). `parent_pin` is fixed to the
# parent link; `child_pin` turns with the joint (its coordinates at joint angle 0). Pin
# placement follows one design rule (chosen): over the joint range the cylinder angle
# stays within 12..168 degrees (no dead centre), the retracted length is at least the
# stroke plus 0.10 m of dead length, and the shortest moment arm is as long as the
# bracket sizes allow.
# retracted_length and stroke are the mechanical cylinder's; a test checks that every
# joint limit maps inside the stroke with `cushion` to spare.
cylinders:
  leg:
    coxa:
      parent_pin: [-0.0174, -0.4997, 0.05]
      child_pin: [0.29, 0.0, 0.05]
      bore_diameter: 0.063  # [m]
      rod_diameter: 0.036   # [m]
      retracted_length: 0.412
      stroke: 0.310
      max_velocity: 0.35    # [m/s] flow-limited (chosen)
    femur:
      parent_pin: [0.2025, -0.5648, 0.0]
      child_pin: [0.21, 0.0, 0.0]
      bore_diameter: 0.080
      rod_diameter: 0.045
      retracted_length: 0.421
      stroke: 0.322
      max_velocity: 0.35
    tibia:
      parent_pin: [-0.5670, -0.1632, 0.0]
      child_pin: [0.19, 0.0, 0.0]
      bore_diameter: 0.080
      rod_diameter: 0.045
      retracted_length: 0.418
      stroke: 0.318
      max_velocity: 0.35
  arm:
    arm_1:
      parent_pin: [0.1042, -0.5909, 0.08]
      child_pin: [0.18, 0.0, 0.08]
      bore_diameter: 0.063
      rod_diameter: 0.036
      retracted_length: 0.429
      stroke: 0.324
      max_velocity: 0.25
    arm_2:
      parent_pin: [0.5361, -0.5938, 0.0]
      child_pin: [0.28, 0.0, 0.0]
      bore_diameter: 0.100
      rod_diameter: 0.056
      retracted_length: 0.557
      stroke: 0.451
      max_velocity: 0.25
    arm_3:
      parent_pin: [-0.4901, -0.4998, 0.0]
      child_pin: [0.22, 0.0, 0.0]
      bore_diameter: 0.080
      rod_diameter: 0.045
      retracted_length: 0.500
      stroke: 0.379
      max_velocity: 0.25
  # Each manipulator module (paper Fig. 3, eqs. 2-5): the primary cylinder KL on one
  # side, the auxiliaries P and Q on the other, offset by +-w along the joint axis so
  # that their lengths equal the virtual cylinder MR in the module's plane. KL shortens
  # when P and Q lengthen (the paper's opposite extension directions). One template for
  # the three modules whatever their axis (the pins are in joint-plane coordinates).
  # Placed for +-0.90 rad (chosen): parent pins 0.60 m out along -v, child pins 0.20 m
  # along +-u, so the pin angle psi runs 38..142 deg about the axis, the cylinder meets
  # its lever at 29..126 deg, the lengths 0.460..0.767 m fit the stroke with the cushion
  # and the retracted length 0.448 m >= stroke 0.330 m + 0.10 m; moment arms 0.097..0.199 m.
  manip_module:
    kl:
      parent_pin: [0.0, -0.60, 0.0]
      child_pin: [-0.20, 0.0, 0.0]
      bore_diameter: 0.063
      rod_diameter: 0.036
      retracted_length: 0.448
      stroke: 0.330
      max_velocity: 0.20
    p:
      parent_pin: [0.0, -0.60, 0.12]
      child_pin: [0.20, 0.0, 0.12]
      bore_diameter: 0.050
      rod_diameter: 0.028
      retracted_length: 0.448
      stroke: 0.330
      max_velocity: 0.20
    q:
      parent_pin: [0.0, -0.60, -0.12]
      child_pin: [0.20, 0.0, -0.12]
      bore_diameter: 0.050
      rod_diameter: 0.028
      retracted_length: 0.448
      stroke: 0.330
      max_velocity: 0.20
