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
  real_time_factor: 1.0        # [-] at most this fast (0: as fast as the machine can)
