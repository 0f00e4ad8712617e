# Whole-body controller (curtainbot_wbc): rate, priorities, gains, contact model, solver.
# SI units. Loaded by the `wbc` node as its parameter file and by the core's WbcConfig.
#
# Priorities, highest first (level 1, physical consistency, is implicit and always
# first: floating-base dynamics, stance feet fixed, unilateral normal forces in
# [normal_force_min, normal_force_max], friction pyramids, joint torques inside the
# cylinder-derived state-dependent bounds, joint position and velocity limits as
# acceleration bounds). Why this order: the panel is the job - it must reach its mark
# to the millimetre, so the end-effector comes right after physics; the trunk and the
# swing feet are the means of getting it there (the legs serve the arm), so they give
# way first when the two conflict; posture and the global torque / contact-force
# minimization (the paper's "global torque optimization") only use what freedom is left.
# Each task level is solved as least squares with its residual as slack, so an
# infeasible level degrades (reports its slack) instead of failing.
levels:
  - [end_effector]
  - [trunk, swing_feet]
  - [posture, torque, contact_forces]

rate: 500.0                    # [Hz] control rate
status_rate: 100.0             # [Hz] wbc_status, the latest cycle's (its nested messages cost ~1 ms to build and every subscriber's time to read)
stale_timeout: 0.1             # [s] inputs older than this hold the last safe posture
backend: daqp                  # daqp (direct, persistent) | qpsolvers:<solver> e.g. qpsolvers:proxqp

friction_coefficient: 0.6      # [-] mu; the pyramid is inscribed in the cone (mu / sqrt(2) per axis)
normal_force_min: 100.0        # [N] unilateral contact with a margin against lift-off
normal_force_max: 15000.0      # [N]
contact_damping: 20.0          # [1/s] stance-foot velocity damping (acceleration = -k v)
limit_horizon: 0.05            # [s] horizon over which position / velocity limits become acceleration bounds
regularization: 1.0e-6         # [-] Tikhonov term: every level's Hessian positive definite and well conditioned (1e-9 made daqp report false infeasibility on saturated levels)
integration_leak: 0.1          # [-] per cycle, pulls the integrated desired joint state towards the measured one (0.02 let the arm oscillate on its hydraulic resonance in the closed-loop simulation; 0.1 tracks the ee to < 1 mm)

tasks:
  end_effector:                # ee_link pose (6D) in odom
    weight: 1.0
    kp: [400.0, 400.0, 400.0, 400.0, 400.0, 400.0]   # [1/s^2] linear xyz, angular xyz
    kd: [40.0, 40.0, 40.0, 40.0, 40.0, 40.0]         # [1/s]
  trunk:                       # base_link pose (6D) in odom
    weight: 1.0
    kp: [100.0, 100.0, 100.0, 200.0, 200.0, 200.0]
    kd: [20.0, 20.0, 20.0, 28.0, 28.0, 28.0]
  swing_feet:                  # leg<i>_foot position (3D) of each swing leg, in odom
    weight: 1.0
    kp: [400.0, 400.0, 400.0]
    kd: [40.0, 40.0, 40.0]
  posture:                     # joint posture towards the reference configuration
    weight: 1.0e-2
    kp: 25.0                   # [1/s^2]
    kd: 10.0                   # [1/s]
  torque:                      # global joint-torque minimization [1/(N m)^2]
    weight: 1.0e-6
  contact_forces:              # contact-force minimization [1/N^2]
    weight: 1.0e-8

# Plausibility limits on the targets (README, "Plausibility limits", says why each number):
# outside one the WBC rejects the input and holds (WbcStatus.mode HOLDING, the limit named in
# fallback_reason, one WARN per episode). Distances are from the frame as measured this cycle.
# The defaults of PlausibilityLimits are these numbers (a test keeps them equal).
plausibility:
  end_effector_position: 0.1        # [m] ee target from the measured ee_link (nominal <= 7 mm)
  end_effector_orientation: 0.15    # [rad] (nominal <= 0.005)
  trunk_position: 0.1               # [m] trunk target from the measured base_link (nominal <= 4 mm)
  trunk_orientation: 0.15           # [rad] (nominal <= 0.001)
  swing_foot_position: 0.15         # [m] each swing-foot target from the measured foot (nominal <= 19 mm)
  trunk_height_min: 0.6             # [m] trunk target above the stance feet's ground contacts (planner: 0.70)
  trunk_height_max: 1.05            # [m] (planner: 0.98)
  trunk_linear_velocity: 0.5        # [m/s] (nominal <= 0.15)
  trunk_angular_velocity: 0.3       # [rad/s] (nominal <= 0.095)
  trunk_linear_acceleration: 0.5    # [m/s^2] (nominal <= 0.077)
  trunk_angular_acceleration: 0.3   # [rad/s^2] (nominal <= 0.051)
  end_effector_linear_velocity: 2.0       # [m/s] (nominal <= 0.74, the ceiling task's transfer)
  end_effector_angular_velocity: 1.5      # [rad/s] (nominal <= 0.49)
  end_effector_linear_acceleration: 1.5   # [m/s^2] (nominal <= 0.38)
  end_effector_angular_acceleration: 1.0  # [rad/s^2] (nominal <= 0.25)
  foot_velocity: 1.5                # [m/s] every foot's target (nominal <= 0.56)
  foot_acceleration: 3.0            # [m/s^2] (nominal <= 0.93)
  max_future_stamp: 0.05            # [s] an input's stamp at most this far ahead of the WBC's clock
  base_position_sigma: 0.05         # [m] base_state's position sigma (its covariance) at most; the estimator's bound, same
  frame_id: odom                    # header.frame_id of the targets and base_state
