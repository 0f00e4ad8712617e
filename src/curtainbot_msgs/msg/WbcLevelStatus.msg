# One priority level of the WBC's hierarchical QP in one control cycle.

uint8 STATUS_SOLVED=0
# Solved, but the level's tasks could not all be met: their slacks are non-zero.
uint8 STATUS_RELAXED=1
# The solver failed or returned a non-finite solution; the cycle fell back.
uint8 STATUS_FAILED=2
# The level has no active task in this cycle.
uint8 STATUS_SKIPPED=3

# 1 is the highest priority (physical consistency).
uint8 priority
# Names of the tasks and constraints of this level.
string[] tasks
# One of the STATUS_* constants above.
uint8 status
# Wall time spent solving this level [s].
float64 solve_time
# Euclidean norm of the level's slack variables (0 when all its tasks are met), in the
# units of the level's task residuals.
float64 slack_norm
