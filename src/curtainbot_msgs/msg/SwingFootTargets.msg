# Foot targets of all six legs, sampled by the planner (planner -> wbc).
# header.frame_id is the world frame (odom).
std_msgs/Header header

# Exactly six entries, in leg order leg1 .. leg6.
FootTarget[6] feet
