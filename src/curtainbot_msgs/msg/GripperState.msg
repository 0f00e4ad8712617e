# The vacuum gripper (suction frame on ee_link), as the motion controller reports it.

# The PC's last suction command: true = suction on (vacuum valve open to the pump).
bool suction_commanded
# The controller's valve state: true = the cup is connected to the vacuum supply. The
# controller's fail-safe keeps it true through e-stop, faults, HOLD and heartbeat loss.
bool suction_on
# Vacuum in the cup below ambient pressure [Pa] (0: none; positive: holding).
float64 vacuum
# Vacuum the cup needs to hold the configured panel with its safety factor [Pa].
float64 hold_threshold
# The panel-present switch of the suction frame.
bool panel_present
# true while suction_on, panel_present and vacuum >= hold_threshold.
bool holding
# Age of the newest gripper feedback at publication [s] (inf: never received).
float64 feedback_age
