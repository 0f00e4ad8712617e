# Simulated runs of the whole graph (curtainbot_sim, run by curtainbot_bringup's
# run_scenario): the world and start, the operator's goal (as the planner's actions take
# it), and the bounds the run's metrics must meet. The `machine` node builds the world of
# its `scenario` parameter; run_scenario sends the goal, records the bag and judges it.
# SI units, angles in rad (metrics whose name ends in _deg: degrees). Targets: ee_link (the
# suction face) at release, in odom; target_rpy: R = Rz(yaw) Ry(pitch) Rx(roll).
# Metric names starting with min_ must reach their bound, all others stay at or below it.
# Every run also checks: goal succeeded, stability margin >= 0, no cylinder outside its
# stroke, no cylinder force over its limit, base_link above 0.5 m, trunk tilt (5 deg unless
# given). The docking metrics compare the simulation's ground-truth ee_link pose with the
# planner's target stream (RMS over the phase) and with the goal's mark (at release).
# A `fault:` section {phase, after [s] into it, action: kill_wbc | kill_planner | estop |
# vacuum_leak, observe [s], default 10} makes a fault run (curtainbot_bringup.fault_injection):
# the fault is injected once, the run observes `observe` s of sim time and ends; the goal's
# success and the docking metrics do not count. Judged over the window instead (defaults in
# scenario_metrics.FAULT_BOUNDS): the panel's drop and its offset from ee_link (not for a
# leak), base motion, stance-foot slide, the goal ended with a reason (not for a killed
# planner), no reactivation of the driver, and, where given, its active time after the fault.
scenarios:
  stand:
    description: stand still with the panel on its rack (the graph's smoke test)
    goal: {action: stand}
    time_limit: 6.0

  turn_360:
    description: "paper experiment 1: fixed-point turning by 360 deg (tripod gait)"
    panel: false
    goal: {action: turn_in_place, angle: 6.283185307179586}
    time_limit: 90.0
    bounds:
      heading_error_deg: 1.0
      max_base_drift: 0.05          # [m] horizontal, from the start
      max_stance_foot_slip: 0.01    # [m] horizontal travel of a stance foot
      max_trunk_tilt_deg: 3.0

  wall_walking:
    description: "paper experiment 2 and the main job: wall panel (100 kg) docked while the trunk walks 0.055 m/s along the facade"
    start: [0.0, -0.65, 0.0]  # the transfer phase walks 8 cm more than before: plans reach from -0.59 m to beyond -0.95 m
    goal:
      action: install_panel
      task: wall
      target_position: [2.5, 0.0, 1.6]
      target_rpy: [0.0, 0.0, 0.0]
      panel_mass: 100.0
      walk_velocity: [0.0, 0.055, 0.0]  # commanded above the 0.05 m/s the experiment asks for
    time_limit: 60.0
    bounds:
      min_walk_speed_during_docking: 0.05  # [m/s] trunk, horizontal, from align start to dock end
      dock_ee_position_rms: 0.005
      dock_ee_orientation_rms_deg: 0.5
      final_docking_error: 0.003
      final_docking_orientation_error_deg: 0.5

  pose_adjust_walking:
    description: "paper experiment 3: the held panel (100 kg) turned 10 deg about the vertical while the trunk walks 0.06 m/s along the facade, then docked"
    start: [0.0, -0.8, 0.0]
    goal:
      action: install_panel
      task: wall
      target_position: [2.4, 0.0, 1.6]
      target_rpy: [0.0, 0.0, 0.0]
      panel_mass: 100.0
      walk_velocity: [0.0, 0.06, 0.0]
      angle_adjustment: [0.0, 0.0, 0.17453292519943295]
    time_limit: 70.0
    bounds:
      min_walk_speed_during_docking: 0.05
      adjust_ee_position_rms: 0.005
      adjust_ee_orientation_rms_deg: 0.5
      dock_ee_position_rms: 0.005
      dock_ee_orientation_rms_deg: 0.5
      final_docking_error: 0.003
      final_docking_orientation_error_deg: 0.5

  wall_standing:
    description: wall panel (100 kg) onto a facade mark 2.5 m ahead, walking slowly toward it
    goal:
      action: install_panel
      task: wall
      target_position: [2.5, 0.0, 1.6]
      target_rpy: [0.0, 0.0, 0.0]
      panel_mass: 100.0
      walk_velocity: [0.015, 0.0, 0.0]
    time_limit: 60.0
    bounds:
      dock_ee_position_rms: 0.005
      dock_ee_orientation_rms_deg: 0.5
      final_docking_error: 0.003
      final_docking_orientation_error_deg: 0.5

  ceiling:
    description: "paper experiment 4: ceiling panel (100 kg) pressed up onto a 3.4 m ceiling"
    goal:
      action: install_panel
      task: ceiling
      target_position: [1.2, 0.0, 3.4]
      target_rpy: [0.0, -1.5707963267948966, 0.0]
      panel_mass: 100.0
    time_limit: 60.0
    bounds:
      final_docking_error: 0.003
      final_docking_orientation_error_deg: 0.5

  floor:
    description: "paper experiment 5: floor panel (100 kg) laid face-up onto a floor mark"
    goal:
      action: install_panel
      task: floor
      target_position: [1.3, 0.0, 0.1]
      target_rpy: [0.0, 1.5707963267948966, 0.0]
      panel_mass: 100.0
    time_limit: 60.0
    bounds:
      final_docking_error: 0.003
      final_docking_orientation_error_deg: 0.5

  # Issue 13's faults (they pass once the release gate, the machine-health supervision, the
  # gripper, the latched HOLD and the lockstep timeout are in).
  fault_wbc_killed_dock:
    description: "the WBC killed 0.5 s into dock (wall_walking): the driver holds, the panel stays on the cup, the goal ends with the reason"
    start: [0.0, -0.65, 0.0]  # as wall_walking
    goal:
      action: install_panel
      task: wall
      target_position: [2.5, 0.0, 1.6]
      target_rpy: [0.0, 0.0, 0.0]
      panel_mass: 100.0
      walk_velocity: [0.0, 0.055, 0.0]
    time_limit: 60.0
    fault: {phase: dock, after: 0.5, action: kill_wbc, observe: 10.0}
    bounds:
      max_panel_drop_after_fault: 0.005            # [m] ground truth, below its height at the fault
      max_panel_offset_from_ee_after_fault: 0.005  # [m] the panel moves with the cup
      max_base_motion_after_fault: 0.010           # [m] base_link from where it was
      max_stance_foot_slide_after_fault: 0.005     # [m] contact point of each stance foot
      max_driver_reactivations_after_fault: 0      # nothing moves again without an operator enable
      max_driver_active_after_fault: 0.0           # [s] from 0.1 s after the fault: the watchdog's HOLD

  fault_planner_killed_dock:
    description: "the planner killed 0.5 s into dock (wall_walking): the WBC holds on stale targets, the panel stays on the cup (the goal is lost)"
    start: [0.0, -0.65, 0.0]  # as wall_walking
    goal:
      action: install_panel
      task: wall
      target_position: [2.5, 0.0, 1.6]
      target_rpy: [0.0, 0.0, 0.0]
      panel_mass: 100.0
      walk_velocity: [0.0, 0.055, 0.0]
    time_limit: 60.0
    fault: {phase: dock, after: 0.5, action: kill_planner, observe: 10.0}
    bounds:
      max_panel_drop_after_fault: 0.005            # [m] ground truth, below its height at the fault
      max_panel_offset_from_ee_after_fault: 0.005  # [m] the panel moves with the cup
      max_base_motion_after_fault: 0.010           # [m] base_link from where it was
      max_stance_foot_slide_after_fault: 0.005     # [m] contact point of each stance foot
      max_driver_reactivations_after_fault: 0      # nothing moves again without an operator enable

  fault_estop_dock:
    description: "e-stop 0.5 s into dock (wall_walking): all axes FAULT, the panel stays on the cup, the planner stops with the reason"
    start: [0.0, -0.65, 0.0]  # as wall_walking
    goal:
      action: install_panel
      task: wall
      target_position: [2.5, 0.0, 1.6]
      target_rpy: [0.0, 0.0, 0.0]
      panel_mass: 100.0
      walk_velocity: [0.0, 0.055, 0.0]
    time_limit: 60.0
    fault: {phase: dock, after: 0.5, action: estop, observe: 10.0}
    bounds:
      max_panel_drop_after_fault: 0.005            # [m] ground truth, below its height at the fault
      max_panel_offset_from_ee_after_fault: 0.005  # [m] the panel moves with the cup
      max_base_motion_after_fault: 0.010           # [m] base_link from where it was
      max_stance_foot_slide_after_fault: 0.005     # [m] contact point of each stance foot
      max_driver_reactivations_after_fault: 0      # nothing moves again without an operator enable
      max_driver_active_after_fault: 0.0

  fault_vacuum_lift:
    description: "a vacuum leak 1 s into lift (wall task, 100 kg panel, standing): VACUUM_LOST within one gripper feedback period (and the leak's fall to the hold threshold), the robot stops"
    goal:
      action: install_panel
      task: wall
      target_position: [2.5, 0.0, 1.6]
      target_rpy: [0.0, 0.0, 0.0]
      panel_mass: 100.0
      walk_velocity: [0.015, 0.0, 0.0]
    time_limit: 60.0
    fault: {phase: lift, after: 1.0, action: vacuum_leak, observe: 10.0}
    bounds:
      max_base_motion_after_fault: 0.010
      max_stance_foot_slide_after_fault: 0.005
      max_driver_reactivations_after_fault: 0
      max_driver_active_after_fault: 0.2  # [s] the leak's 0.11 s to the threshold, then the fault's stop
      # [s] leak -> driver_status with VACUUM_LOST: 80 -> 40 kPa hold threshold in 82-110 ms
      # (simulated gripper, leak_tau 0.1 s), + one MC_Gripper period 10 ms, + one driver tick
      # 5 ms, + the leak call taking effect at the next physics step (2 ms): 0.13 s, bound 0.15 s
      max_vacuum_fault_latency: 0.15

  fault_wbc_killed_tripod:
    description: "the WBC killed mid-stride 1.3 s into align (wall_walking, panel held, three feet down): the machine stays on its tripod"
    start: [0.0, -0.65, 0.0]  # as wall_walking
    goal:
      action: install_panel
      task: wall
      target_position: [2.5, 0.0, 1.6]
      target_rpy: [0.0, 0.0, 0.0]
      panel_mass: 100.0
      walk_velocity: [0.0, 0.055, 0.0]
    time_limit: 60.0
    fault: {phase: align, after: 1.3, action: kill_wbc, observe: 10.0}
    bounds:
      max_panel_drop_after_fault: 0.005            # [m] ground truth, below its height at the fault
      max_panel_offset_from_ee_after_fault: 0.005  # [m] the panel moves with the cup
      max_base_motion_after_fault: 0.010           # [m] base_link from where it was
      max_stance_foot_slide_after_fault: 0.005     # [m] contact point of each stance foot
      max_driver_reactivations_after_fault: 0      # nothing moves again without an operator enable
      max_driver_active_after_fault: 0.0
