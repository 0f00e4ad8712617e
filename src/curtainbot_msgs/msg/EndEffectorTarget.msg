# Desired motion of ee_link (the suction-cup frame), sampled by the planner (planner -> wbc).
# header.frame_id is the world frame (odom); the plan is held in the world frame while the
# trunk walks, so that the arm compensates the walking.
std_msgs/Header header

# Pose of ee_link in header.frame_id. position [m], orientation unit quaternion.
geometry_msgs/Pose pose
# Twist of ee_link: linear [m/s] and angular [rad/s], expressed in header.frame_id.
geometry_msgs/Twist twist
# Acceleration of ee_link: linear [m/s^2] and angular [rad/s^2], in header.frame_id.
geometry_msgs/Accel accel

# Suction command: true holds the panel on the cup.
bool suction_on
# Mass carried on ee_link [kg]: 0 without a panel, up to 100 with one (WBC payload model).
float64 payload_mass
# Installation phase that produced this sample (for example "approach", "dock"); empty when idle.
string phase
