# CurtainBot planner parameters (ROS 2 parameter file of the `planner` node; the core's
# PlannerConfig defaults are the same numbers, and load_planner_config merges this file
# over them). SI units: s, Hz, m, rad, kg. Every number is our choice for a ~1.3 t
# hydraulic hexapod; the paper gives none.
planner:
  ros__parameters:
    rate: 100.0            # [Hz] target sampling / publishing rate
    state_timeout: 0.5     # [s] base_state / joint_states older than this: hold
    feedback_rate: 10.0    # [Hz] action feedback
    stop_time: 2.0         # [s] smooth stop on cancel or stale state
    gait:
      pattern: tripod      # tripod | ripple | wave
      cycle_time: 4.0      # [s] one gait cycle (tripod: 2 s swing, 2 s stance)
      duty_factor: 0.5     # [-] stance fraction; >= 0.5 keeps 3 feet down (ripple: 0.667, wave: 0.833 typical)
      step_height: 0.10    # [m] swing apex above the ground
      stride: 0.30         # [m] largest foot travel relative to the trunk per stance: 0.15 m/s, 0.095 rad/s
      skip_step_below: 0.002  # [m] do not step to a foothold closer than this
    trunk:
      standing_height: 0.84   # [m] base_link above the ground (feet at (0.93, 0, -0.76) in the leg frames)
      min_height: 0.70        # [m] lowest trunk the arm may ask for
      max_height: 0.98        # [m] highest trunk the arm may ask for
      max_pitch: 0.08         # [rad] largest trunk pitch the arm may ask for
      posture_candidates: 8   # [-] trunk heights tried (each at pitch 0, +-max_pitch)
      ramp_time: 3.0          # [s] velocity ramps
      posture_time: 3.0       # [s] height / attitude changes of walk and cmd_vel plans
      foothold_radius: 0.93   # [m] nominal foothold from the coxa axis
      ground_height: 0.0      # [m] flat ground in odom
      velocity_command_horizon: 1.0  # [s] a cmd_vel is followed this long after its arrival, then the trunk stops
    stability:
      margin: 0.10         # [m] COM ground projection at least this far inside the support polygon
    arm:
      # [rad] arm_1..manip_3 while walking: slew, yaw and roll at zero, the panel vertical
      # (arm_2 + arm_3 + manip_1 = 0), ee_link 2.34 m ahead of and 0.43 m above base_link,
      # every joint at least 0.15 rad inside its limits
      carry_joint_positions: [0.0, 0.6, -1.35, 0.75, 0.0, 0.0]
      ik_position_tolerance: 0.001     # [m]
      ik_orientation_tolerance: 0.002  # [rad]
      ik_iterations: 100
      ik_damping: 0.001
    task:
      lift_height: 0.15        # [m] after pick, up
      approach_standoff: 0.15  # [m] approach ends this far before the target (along its -x)
      dock_standoff: 0.04      # [m] align ends here; the slow dock (8 mm/s) covers it
      retract_distance: 0.15   # [m] back along -x after release
      phases:                  # duration [s], tolerances at the phase's end [m, rad], timeout from its start [s]
        pick:     {duration: 2.0, position_tolerance: 0.010, orientation_tolerance: 0.02,   timeout: 6.0}
        lift:     {duration: 3.0, position_tolerance: 0.010, orientation_tolerance: 0.02,   timeout: 8.0}
        approach: {duration: 6.0, position_tolerance: 0.010, orientation_tolerance: 0.02,   timeout: 14.0}
        adjust:   {duration: 4.0, position_tolerance: 0.005, orientation_tolerance: 0.0087, timeout: 10.0}  # only with an angle adjustment
        align:    {duration: 4.0, position_tolerance: 0.005, orientation_tolerance: 0.0087, timeout: 10.0}
        dock:     {duration: 5.0, position_tolerance: 0.003, orientation_tolerance: 0.0087, timeout: 12.0}
        # held at the mark, suction on, while the WBC's payload ramps from the panel mass to 0 (duration:
        # the transfer time): the mount's clips take the load
        transfer: {duration: 1.5, position_tolerance: 0.003, orientation_tolerance: 0.0087, timeout: 4.0}
        # the release gate (see release.*) must say yes within timeout; then suction off, confirmed by the gripper
        release:  {duration: 1.5, position_tolerance: 0.003, orientation_tolerance: 0.0087, timeout: 4.0}
        retract:  {duration: 3.0, position_tolerance: 0.010, orientation_tolerance: 0.02,   timeout: 8.0}
    turn:
      final_heading_tolerance: 0.01745  # [rad] 1 deg
      drift_tolerance: 0.05             # [m]
    walk:
      position_tolerance: 0.05   # [m]
      heading_tolerance: 0.0349  # [rad]
      max_distance: 20.0         # [m] a walk_to goal farther than this is refused at once
    health:
      status_timeout: 0.25       # [s] driver_status / wbc_status older than this: the machine is not following
      abort_timeout: 2.0         # [s] a goal paused this long (health lost) aborts, the panel held
    release:
      max_carried_fraction: 0.3  # [-] release only when the arm carries at most this fraction of the panel mass
    # The final docking closed on a total station's prism on the suction frame
    # (estimation/suction_prism, in odom): the end-effector target shifted by the nominal model's
    # measured error there (curtainbot_planner.docking_correction).
    docking_correction:
      enabled: true
      prism: [-0.1, 0.0, 0.2]    # [m] the prism in ee_link (config/sim.yaml's suction_prism.prism)
      window: 3.0                # [s] residuals averaged
      min_fixes: 10              # [-] fewer in the window: no correction (the shift returns to zero)
      gate: 0.01                 # [m] residuals this far from the window's median are not averaged (reflections)
      max_correction: 0.02       # [m] a larger error is refused and reported
      max_rate: 0.002            # [m/s] the applied shift's rate of change
      history: 1.0               # [s] model positions kept for the fixes' latency (50-150 ms)
      max_tilt_std: 0.035        # [deg] fixes taken while base_state's roll or pitch std is larger are not kept (the estimator's start-up)
