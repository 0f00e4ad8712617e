# Contact force of one stance foot, as solved by the WBC.

# Leg name: leg1 .. leg6.
string leg_name
# Force exerted by the ground on the foot [N], expressed in odom.
geometry_msgs/Vector3 force
# Friction usage: tangential / (mu * normal) [-]; 1 is the edge of the friction pyramid.
float64 friction_ratio
