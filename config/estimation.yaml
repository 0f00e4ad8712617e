# The base estimator (curtainbot_estimation): an error-state EKF with IMU propagation, gyro and
# accelerometer bias states and the stance feet measured by leg kinematics. Plain YAML read by
# curtainbot_estimation.estimation_config (the node takes its path as parameter
# `estimation_config`). SI units; every number is our choice for an industrial MEMS IMU on a
# ~1.3 t hydraulic hexapod unless it says where it comes from.
noise:                        # continuous-time densities, and the start's standard deviations
  gyro_noise: 1.0e-4          # [rad/s/sqrt(Hz)] angle random walk; the MEMS class's 0.2 deg/sqrt(h) is 5.8e-5, with margin for vibration
  accel_noise: 1.0e-3         # [m/s^2/sqrt(Hz)] velocity random walk (0.05 m/s/sqrt(h) is 8.3e-4)
  gyro_bias_walk: 1.0e-6      # [rad/s^2/sqrt(Hz)] bias instability (5 deg/h) as a random walk
  accel_bias_walk: 1.0e-5     # [m/s^3/sqrt(Hz)]
  foot_walk: 3.0e-4           # [m/sqrt(s)] how far a stance foot may creep on the ground
  foot_kinematics: 5.0e-4     # [m] a foot point's error per axis and sample; replayed wall_walking: 2 mm gave 3.0 mm RMS, 0.5 mm 1.7 mm
  initial_tilt: 0.01          # [rad] roll / pitch before the first kinematics update (the levelling's accelerometer bias: 1 mg = 1 mrad); below max_tilt_sigma
  initial_velocity: 0.01      # [m/s] standing at start
  initial_gyro_bias: 5.0e-4   # [rad/s] turn-on bias after the start-up's averaging
  initial_accel_bias: 0.02    # [m/s^2] 2 mg
  slip_gate: 0.999            # [-] chi-square probability of a stance foot's innovation (3 dof); beyond: a slip, re-anchored
  fix_noise: 0.002            # [m] a total station's fix per axis (1-3 mm at site distances)
  fix_gate: 0.999             # [-] chi-square probability of a fix's innovation (3 dof); beyond: an outlier (a reflection, a jump), not used
contact:                      # vertical support force from the joint efforts, F = -J^-T tau
  stance_on: 800.0            # [N] contact while scheduled stance; a standing leg carries 1.3-2.4 kN
  swing_on: 1500.0            # [N] while scheduled swing (an early touchdown); a swing leg's own weight reads ~300 N
  off_fraction: 0.5           # [-] contact ends below this fraction of the threshold
estimator:
  imu_rpy: [0.0, 0.0, 0.0]    # [rad] the IMU's axes in base_link (roll, pitch, yaw); the IMU at base_link's origin
  joint_sigma: 1.0e-4         # [rad] joint angle noise: the transducers' 10 um over ~0.1 m lever arms
  init_duration: 0.2          # [s] of IMU samples standing still: levelling and the gyro's turn-on bias
  max_imu_gap: 0.05           # [s] a longer gap is not integrated: re-initialise (the machine must stand)
  imu_timeout: 0.05           # [s] no IMU sample this long: the estimate is invalid
  joint_timeout: 0.05         # [s] no joint state this long: invalid
  max_position_sigma: 0.05    # [m] beyond: invalid
  max_tilt_sigma: 0.02        # [rad] beyond: invalid
  # The total station (total_station/prism, geometry_msgs/PointStamped in map): where its prism sits on the
  # machine, and odom's pose in map - the site's setup measures it at the start (the simulation: map = odom).
  prism: [0.0, 0.0, 0.7]      # [m] the prism in base_link (config/sim.yaml's total_station.prism)
  map_from_odom: [0.0, 0.0, 0.0, 0.0]  # x, y, z [m], yaw [rad] of odom in map
  max_fix_age: 0.5            # [s] a fix measured longer ago than this (at its use) is not used
  # The ground gives under a foot (pad, soil; the simulation's contact): its centre sinks F_z / k. Fitted in
  # the simulation from /sim/foot_positions against the support force (wall_walking, 3500 stance samples):
  # sinking = F_z / 6.45e5 + 0.5 mm above 1.5 kN, softer below. On the machine: stand on six legs, then
  # on each tripod, and fit the feet's heights (total station on a prism) against the legs' loads.
  ground_stiffness: 6.45e5    # [N/m]
  measure_load: 1500.0        # [N] a foot is measured only while it carries this much (where the sinking is linear)
  settle_time: 0.1            # [s] and once it has for this long: a touchdown is an impact for ~0.1 s
