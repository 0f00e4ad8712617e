# One WBC task's tracking error in one control cycle (priorities and weights as data).

string name
# Priority level of the task (1 = highest).
uint8 priority
# Weight of the task within its level [-].
float64 weight
# Norm of the task's linear / positional error [m] (0 for tasks without one).
float64 linear_error
# Norm of the task's angular error [rad] (0 for tasks without one).
float64 angular_error
