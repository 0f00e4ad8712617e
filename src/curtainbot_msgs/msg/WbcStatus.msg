# Status of one WBC control cycle (wbc -> anyone).
std_msgs/Header header

# Time from state in to command out for this cycle [s].
float64 cycle_time
# One entry per priority level, highest first.
WbcLevelStatus[] levels
# One entry per task.
TaskError[] task_errors
# One entry per stance foot.
ContactForce[] contact_forces
# Signed distance of the centre of mass's ground projection to the support polygon's
# boundary [m]; positive inside.
float64 support_margin
# What this cycle's command is: one of the MODE_* constants.
uint8 MODE_CONTROLLING=0   # the QP's solution for the planner's targets
uint8 MODE_HOLDING=1       # an input is missing, stale, invalid or implausible: holding the last safe posture
uint8 MODE_FALLBACK=2      # the solve failed: the last good command
uint8 mode
# true when this cycle's command is the last good command (failed solve or bad input).
bool fallback_active
# Human-readable reason when fallback_active is true.
string fallback_reason
# Solves that failed since the node started [-].
uint32 failed_solves
