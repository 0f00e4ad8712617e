# State of one hydraulic cylinder, decoded from the motion controller's feedback.

# CiA 408 device states of the cylinder's axis.
uint8 STATE_INIT=0
uint8 STATE_DISABLED=1
uint8 STATE_HOLD=2
uint8 STATE_ACTIVE=3
uint8 STATE_FAULT_REACTION=4
uint8 STATE_FAULT=5

# Cylinder name (30 in all, mapped to joints in config/robot.yaml).
string name
# Joint this cylinder drives.
string joint
# Pin-to-pin length [m].
float64 length
# Extension from the fully retracted length [m] (0 .. stroke).
float64 extension
# Rate of change of the length [m/s]; positive extends.
float64 velocity
# Cap-side chamber pressure A [Pa] (gauge).
float64 pressure_a
# Rod-side chamber pressure B [Pa] (gauge).
float64 pressure_b
# Net piston force from the pressures: pressure_a * area_a - pressure_b * area_b [N];
# positive pushes (extends).
float64 force
# Length set-point last sent to the motion controller [m].
float64 length_setpoint
# CiA 408 device state of the axis: one of the STATE_* constants above.
uint8 state
# Motion controller fault code (0: none); see config/curtainbot.dbc.
uint32 fault_code
