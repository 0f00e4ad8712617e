# States of all 30 cylinders at the feedback rate (driver -> all).
std_msgs/Header header

# All 30 cylinders, in the order of config/robot.yaml (legs 1-6, arm, manipulator).
CylinderState[] cylinders
