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

# The IMU (imu/data, sensor_msgs/Imu, frame imu_link): MuJoCo's gyro and accelerometer on site
# `imu` of base_link with the errors of an industrial MEMS IMU (curtainbot_sim.imu_model). The
# accelerometer reads specific force: at rest +9.81 m/s^2 along the IMU's axis that points up.
# Datasheet units converted to SI: 1 deg/sqrt(h) = pi/180/60 rad/s/sqrt(Hz), 1 deg/h =
# pi/180/3600 rad/s, 1 m/s/sqrt(h) = 1/60 m/s^2/sqrt(Hz), 1 mg = 9.80665e-3 m/s^2. The error
# figures are the class's (industrial MEMS: bias instability ~5 deg/h, ARW ~0.2 deg/sqrt(h),
# VRW ~0.05 m/s/sqrt(h), turn-on bias ~1 mg), not one product's datasheet.
imu:
  rate: 200.0                  # [Hz] output data rate; the physics rate (1 kHz) divided by a whole number: it samples on the physics grid
  # The mounting, imu_link in base_link - what a consumer of imu/data needs (nothing publishes it):
  # v_base = R(rpy) v_imu with URDF's fixed-axis roll-pitch-yaw R = Rz(yaw) Ry(pitch) Rx(roll).
  position: [0.25, 0.0, 0.15]  # [m] imu_link's origin in base_link: on the control cabinet's plate inside the trunk (our choice, no drawing yet)
  rpy: [0.0, 0.0, 0.0]         # [rad] imu_link's axes = base_link's (x forward, y left, z up)
  seed: 11                     # [-] numpy Generator seed: the run's turn-on biases and noise
  gyro_noise_density: 5.818e-5     # [rad/s/sqrt(Hz)] angle random walk 0.2 deg/sqrt(h); per sample sigma = density x sqrt(rate) = 8.2e-4 rad/s
  gyro_bias_instability: 2.424e-5  # [rad/s] 5 deg/h in-run bias stability, modelled as a random walk (bias_time)
  gyro_turn_on_bias: 1.745e-3      # [rad/s] 0.1 deg/s 1-sigma per axis, drawn once per run: bias repeatability of the class (our choice)
  gyro_resolution: 1.332e-4        # [rad/s] LSB of a 16-bit word over +-250 deg/s (our choice; 0: no quantisation)
  accel_noise_density: 8.333e-4    # [m/s^2/sqrt(Hz)] velocity random walk 0.05 m/s/sqrt(h); per sample sigma 1.18e-2 m/s^2
  accel_bias_instability: 4.9e-4   # [m/s^2] 0.05 mg in-run bias stability (our choice for the class), a random walk (bias_time)
  accel_turn_on_bias: 9.81e-3      # [m/s^2] 1 mg 1-sigma per axis, drawn once per run
  accel_resolution: 1.197e-3       # [m/s^2] LSB of a 16-bit word over +-4 g (our choice; 0: no quantisation)
  bias_time: 100.0                 # [s] the bias random walk's 1-sigma excursion over this time is the bias instability (rate random walk density = instability / sqrt(bias_time)); our choice, about the Allan floor's averaging time
# The machine as built, not as drawn (curtainbot_sim.machine_errors): drawn once per run from
# the seed, uniform within the bounds; the controller, the planner and the estimator keep the
# nominal model. Tolerances of a welded and machined frame of this size (our choice).
# Off in the scenarios for now: with them on (and the estimator in the loop) wall_walking's
# panel was gripped 12 mm off on the cup and never clipped (curtainbot_sim README).
machine_errors:
  enabled: false
  seed: 23                     # [-] numpy Generator seed: the run's machine
  link_length: 0.003           # [m] each link's joint-to-joint length within +-3 mm
  joint_zero_offset: 0.0035    # [rad] each joint's zero within +-0.2 deg (a cylinder mount's tolerance)
  mass_fraction: 0.10          # [-] each link's mass within +-10 % (inertia scaled with it)
  chassis_com: 0.02            # [m] the chassis' centre of mass within 2 cm of the drawing's
  cylinder_friction: 300.0     # [N] each cylinder's seal friction (dry), drawn in 50-100 % of this; as joint frictionloss
  transducer_noise: 3.0e-6     # [m] 1 sigma on each measured extension (magnetostrictive class); the CAN feedback's 10 um LSB on top

# A robotic total station on the site's control points tracking a prism on the chassis
# (curtainbot_sim.total_station): `total_station/prism` (geometry_msgs/PointStamped in map, the
# building's frame = the simulation's world), stamped when measured, delivered after the
# latency. The class: 1-3 mm at site distances, 5-20 Hz tracking, 50-150 ms to the PC.
total_station:
  enabled: true
  rate: 10.0                   # [Hz]
  prism: [0.0, 0.0, 0.7]       # [m] the prism in base_link: on a mast above the chassis (our choice)
  noise: 0.002                 # [m] 1 sigma per axis
  latency_min: 0.05            # [s] measurement to delivery, uniform per measurement
  latency_max: 0.15            # [s]
  blocked_rate: 0.02           # [1/s] line-of-sight losses (a worker, a column)
  blocked_duration: 1.5        # [s] each
  outlier_probability: 0.01    # [-] a reflection measured instead of the prism
  outlier_size: 0.05           # [m] how far off it is
  seed: 13                     # [-] numpy Generator seed

# A second robotic total station on a prism on the suction frame (`total_station/suction_prism`,
# same message and class): the planner closes the final docking on it (planner.yaml's
# docking_correction), since the arm's nominal kinematics on the estimated base are a few mm off
# at 3 m of reach (a 0.05 deg tilt error alone is 2-3 mm at the ceiling).
suction_prism:
  enabled: true
  rate: 10.0                   # [Hz]
  prism: [-0.1, 0.0, 0.2]      # [m] the prism in ee_link: on the suction frame, behind the cup's face (our choice)
  noise: 0.002                 # [m]
  latency_min: 0.05            # [s]
  latency_max: 0.15            # [s]
  blocked_rate: 0.02           # [1/s]
  blocked_duration: 1.5        # [s]
  outlier_probability: 0.01    # [-]
  outlier_size: 0.05           # [m]
  seed: 17                     # [-]
