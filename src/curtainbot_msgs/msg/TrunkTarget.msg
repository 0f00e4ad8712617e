# Desired motion of base_link, sampled by the planner at its rate (planner -> wbc).
# header.frame_id is the world frame (odom); header.stamp is the sample's time.
std_msgs/Header header

# Pose of base_link in header.frame_id. position [m], orientation unit quaternion.
geometry_msgs/Pose pose
# Twist of base_link: linear [m/s] and angular [rad/s], both expressed in header.frame_id.
geometry_msgs/Twist twist
# Acceleration of base_link: linear [m/s^2] and angular [rad/s^2], in header.frame_id.
# Feed-forward for the WBC's trunk task.
geometry_msgs/Accel accel
