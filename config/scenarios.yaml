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
    start: [0.0, -0.55, 0.0]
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
