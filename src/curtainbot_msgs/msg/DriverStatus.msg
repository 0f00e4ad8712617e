# The hydraulics driver's safety state, typed (driver -> planner, console, anyone).
# Published at status_rate and at every change of state.
std_msgs/Header header

uint8 STATE_DISABLED=0
uint8 STATE_ENABLING=1
uint8 STATE_ENABLED=2
uint8 STATE_STOPPING=3
uint8 STATE_FAULT=4
uint8 STATE_ESTOP=5

# One of the STATE_* constants above.
uint8 state
# true in ENABLED while following joint_commands (motion set-points are sent; CiA 408 ACTIVE).
bool active
# true when motion resumes only after an operator enable: after a watchdog HOLD, an
# e-stop or a fault (with a reset first when a fault is latched). Never cleared by commands.
bool enable_required
# Latched faults, oldest first; one per (kind, source).
Fault[] faults
# The layout's CAN channels.
string[] channels
# Each channel's lowest axis state from its controller's heartbeat (CiA 408, CylinderState.STATE_*).
uint8[] controller_states
# The vacuum gripper.
GripperState gripper
