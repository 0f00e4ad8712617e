# One leg's foot target (an element of SwingFootTargets).

# Leg name: leg1 .. leg6 (leg1 front-right, numbered counter-clockwise seen from above).
string leg_name
# true: the foot is a stance foot (in contact, must not move); false: it swings and
# the WBC tracks position, velocity and acceleration below.
bool in_contact
# Position of leg<i>_foot [m], in the parent message's header.frame_id (odom).
geometry_msgs/Point position
# Linear velocity [m/s], in the same frame.
geometry_msgs/Vector3 velocity
# Linear acceleration [m/s^2], in the same frame (feed-forward).
geometry_msgs/Vector3 acceleration
