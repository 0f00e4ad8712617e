# bag_recorder parameters (ROS 2 parameter file of curtainbot_bags' `bag_recorder` node;
# the node also reads its defaults from this file as installed in
# share/curtainbot_bags/config, so this is the one place the recorded topics are listed).
# The bag is a rosbag2 directory (metadata.yaml + one .mcap) that `ros2 bag play` replays.
bag_recorder:
  ros__parameters:
    output_dir: bags          # parent directory of the bag (relative: to the working directory)
    bag_name: ""              # bag directory name; empty: curtainbot_<UTC time>, e.g. curtainbot_20250101T120000Z
    storage: mcap             # mcap | sqlite3
    qos_depth: 2000           # [messages] per subscription: 4 s at 500 Hz, no drop behind a slow write
    graph_poll_period: 0.5    # [s] how often topics without a type below are looked up in the graph
    # Topics and their types, index by index. A type given here is subscribed at once
    # (no message lost while discovery runs); an empty type ("") is taken from the graph
    # once a publisher appears.
    topics:
      - /clock
      - /base_state
      - /joint_states
      - /cylinder_states
      - /joint_commands
      - /wbc_status
      - /trunk_target
      - /end_effector_target
      - /swing_foot_targets
      - /diagnostics
      - /sim/ee_pose
      - /sim/panel_pose
      - /sim/foot_positions
      - /driver_status
      - /imu/data
      - /estimation/base_state
      - /total_station/prism
      - /total_station/suction_prism
      - /estimation/suction_prism
      - /estimation/foot_contacts
      - /sim/foot_contacts
    types:
      - rosgraph_msgs/msg/Clock
      - nav_msgs/msg/Odometry
      - sensor_msgs/msg/JointState
      - curtainbot_msgs/msg/CylinderStates
      - curtainbot_msgs/msg/JointCommand
      - curtainbot_msgs/msg/WbcStatus
      - curtainbot_msgs/msg/TrunkTarget
      - curtainbot_msgs/msg/EndEffectorTarget
      - curtainbot_msgs/msg/SwingFootTargets
      - diagnostic_msgs/msg/DiagnosticArray
      - geometry_msgs/msg/PoseStamped   # ground-truth ee_link pose in odom (simulation)
      - geometry_msgs/msg/PoseStamped   # panel pose in odom (simulation)
      - geometry_msgs/msg/PoseArray     # leg1..leg6 foot positions in odom (simulation)
      - curtainbot_msgs/msg/DriverStatus  # the driver's state, faults and gripper (fault scenarios)
      - sensor_msgs/msg/Imu             # the chassis IMU (simulated: MuJoCo's sensors with MEMS errors)
      - nav_msgs/msg/Odometry           # the base estimator's (shadow mode in simulation)
      - geometry_msgs/msg/PointStamped  # the total station's prism fix in map
      - geometry_msgs/msg/PointStamped  # the suction frame's prism fix in map
      - geometry_msgs/msg/PointStamped  # the same carried to odom by the estimator (the planner's docking correction)
      - curtainbot_msgs/msg/FootContacts  # the feet the estimator detects standing
      - curtainbot_msgs/msg/FootContacts  # the feet standing in the simulation (ground truth)
