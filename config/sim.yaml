# The simulated machine (curtainbot_sim): MuJoCo physics behind the simulated motion
# controller on the mock CAN bus. Plain YAML read by curtainbot_sim.sim_config (the
# `machine` node takes its path as parameter `sim_config`). SI units. Every number is our
# choice; the robot itself (geometry, inertias, limits, cylinders) comes from robot.yaml.
physics:
  timestep: 0.001              # [s] MuJoCo step; the servo-valve model advances with it
  integrator: implicitfast     # joint damping and the stiff contacts integrated implicitly
  ground_friction: 0.8         # [-] steel foot pad on concrete (the WBC plans with mu 0.6)
  contact_solref: [0.01, 1.0]  # [s, -] contact time constant and damping ratio (stiff ground)
  noslip_iterations: 10        # [-] MuJoCo's no-slip pass: Coulomb friction without the soft constraint's creep (0: off; then a stance foot creeps ~5-10 mm per stance under tangential load)
  joint_damping: 200.0         # [N m s/rad] seal and linkage friction of every hydraulic joint
  joint_armature: 0.5          # [kg m^2] rotor-like inertia of cylinder and oil column per joint

floor:
  kind: flat                   # flat | rough | stepped
  rough_amplitude: 0.01        # [m] rough: height of the bumps (a height field)
  rough_cell: 0.25             # [m] rough: bump spacing
  step_height: 0.05            # [m] stepped: one step of this height ...
  step_x: 1.5                  # [m] ... starting at this x in odom, across the whole width
  seed: 7

panel:
  size: [0.05, 1.0, 1.0]       # [m] thickness (along ee_link x), width, height; the WBC's plate
  mass: 100.0                  # [kg]
  capture_distance: 0.02       # [m] suction catches the panel when the cup is this close to its back face
  fixture_gap: 0.005           # [m] the mount surface (wall / ceiling / floor) lies this far beyond the panel at its mark
  rack_clearance: 0.002        # [m] the pick-up rack's top below the panel's lower edge
  # The suction frame's cups (together) against the gripper's vacuum (80 kPa supply, 40 kPa hold
  # threshold, curtainbot_hydraulics GripperParameters). 100 kg = 981 N: wall panel (shear):
  # holds above 981 / (0.5 x 0.08) = 24.5 kPa, 3.3 x the weight at 80 kPa; floor panel
  # (normal pull): 12.3 kPa, 6.5 x. Both slip vacuums below the 40 kPa alarm: the alarm comes first.
  cup_area: 0.08               # [m^2] four 160 mm cups
  cup_friction: 0.5            # [-] rubber cup on the panel's back face
  mount_engage_time: 0.2       # [s] the held panel within mount_engage_distance / _angle of its mark this long: the clips engage
  mount_engage_distance: 0.002 # [m] the clips' play: within the docking tolerance (3 mm), so that clips caught on the way in (17 mm out, during dock) never fix the panel short of its mark
  mount_engage_angle: 0.0087   # [rad] 0.5 deg, the docking tolerance

servo:                         # the motion controller's loops (curtainbot_hydraulics ServoParameters)
  valve_bandwidth: 40.0        # [Hz]
  position_gain: 25.0          # [1/s]
  deadband: 2.0e-5             # [m] position-sensor resolution class of a magnetostrictive transducer
  force_gain: 1.0              # [-] spool per unit of force error / capacity (hydraulics.yaml's POSITION_FORCE_FF); 0.2 left the arm's resonance with the panel undamped on hard ground (dock RMS 10 mm)

timing:
  publish_period: 0.002        # [s] /clock and base_state (the WBC's period)
  ground_truth_period: 0.01    # [s] /sim/ee_pose, /sim/panel_pose, /sim/foot_positions
  max_command_lag: 0.001       # [s] the physics waits while the newest joint_commands is older than this (0: never); under one WBC period: lockstep, each tick waits for its command (a 6 ms lag let the WBC work on stale states: dock error 6.9 mm against 1.5 mm)
  max_target_lag: 0.03         # [s] ... or the planner's newest end_effector_target (it streams at 100 Hz)
  lockstep_timeout: 1.0        # [s] of wall clock (0: never): no joint_commands (or end_effector_target) this long, the physics runs on without that gate (a dead WBC must not freeze the machine: the driver's watchdog acts as on the robot)
  real_time_factor: 1.0        # [-] at most this fast (0: as fast as the machine can)
