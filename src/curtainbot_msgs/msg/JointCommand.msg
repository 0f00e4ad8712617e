# Desired joint motion and torque from the WBC to the hydraulics driver (wbc -> driver).
# All arrays have the length of `name`. Names are the 24 actuated joints
# leg<1..6>_{coxa,femur,tibia}, arm_{1,2,3}, manip_{1,2,3}.
std_msgs/Header header

# Joint names; every array below is indexed like this one.
string[] name
# Desired joint position [rad], integrated by the WBC for the hydraulic position loops.
float64[] position
# Desired joint velocity [rad/s].
float64[] velocity
# Desired joint acceleration [rad/s^2] (the QP's solution).
float64[] acceleration
# Joint torque [N m] (the QP's solution), a feed-forward for the cylinder force.
float64[] effort
