# Simulated runs of the whole graph (curtainbot_sim): world and start, the operator's goal
# (as the planner's action takes it), and the bounds the run's metrics must meet. The
# `machine` node builds the world of its `scenario` parameter; the scenario runner sends
# the goal, records the bag and judges the metrics. SI units, angles in rad unless the
# metric's name says deg. Targets are ee_link (the suction face) at release, in odom.
scenarios:
  wall_standing:
    description: wall panel (100 kg) onto a facade mark 2.5 m ahead, walking slowly toward it
    floor: flat
    start: [0.0, 0.0, 0.0]
    goal:
      action: install_panel
      task: wall
      target_position: [2.5, 0.0, 1.6]
      target_rpy: [0.0, 0.0, 0.0]
      panel_mass: 100.0
      walk_velocity: [0.015, 0.0, 0.0]
    time_limit: 60.0
    bounds:
      dock_ee_position_rms: 0.005     # [m] during the dock phase
      dock_ee_orientation_rms_deg: 0.5
      final_docking_error: 0.003      # [m] at release
  stand:
    description: stand still with the panel on its rack (the graph's smoke test)
    floor: flat
    start: [0.0, 0.0, 0.0]
    goal: {action: stand}
    time_limit: 10.0
    bounds: {}
