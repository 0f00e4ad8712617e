# Which of the six feet stand on the ground: the estimator's classification
# (estimation/foot_contacts, from the legs' loads and the gait's schedule) or the simulation's
# ground truth (/sim/foot_contacts, from the physics' contacts).
# header.stamp: when the state held (the estimator's: the joint state it was detected on).
std_msgs/Header header

# Per leg, leg1 .. leg6: true while the foot stands on the ground.
bool[6] in_contact
# The load each foot carries [N], leg1 .. leg6: the estimator's vertical support force from
# the joint efforts, the simulation's normal contact force.
float64[6] load
