# hydraulics_driver parameters (ROS 2 parameter file). Defaults live in
# curtainbot_hydraulics/driver_config.py (DriverConfig); a test checks that this file
# names only real parameters and that it merges over the defaults.
# Times [s], rates [Hz], bitrates [bit/s], lengths [m].
hydraulics_driver:
  ros__parameters:
    interface: virtual            # socketcan on the robot
    layout: legs_left_right_arm   # legs_left (legs 2-4), legs_right (legs 1, 5, 6), arm (arm + manipulator)
    channels: [curtainbot_legs_left, curtainbot_legs_right, curtainbot_arm]  # can0, can1, can2 on the robot
    bitrate: 1000000
    fd: false
    data_bitrate: 0               # FD data phase; 0: same as bitrate
    setpoint_rate: 200.0
    feedback_rate: 200.0          # the controller's feedback rate, for the bus load
    publish_rate: 200.0           # joint_states, cylinder_states: the feedback rate
    diagnostics_rate: 10.0
    command_timeout: 0.0          # watchdog; 0: three set-point periods (15 ms at 200 Hz)
    heartbeat_period: 0.02
    heartbeat_timeout: 0.1
    boot_timeout: 2.0
    feedback_timeout: 0.1
    stale_feedback_frames: 3
    max_checksum_errors: 0
    enable_timeout: 1.0
    stopping_time: 0.1
    max_activation_error: 0.02
    max_command_age: 0.02         # joint_commands older than this by their stamp (driver's clock): rejected
    max_command_future: 0.005     # ... or stamped further ahead than this: rejected
    clamp_warning_margin: 0.005   # [m] of extension: clamping a command by more is a WARN per episode
    status_rate: 50.0             # driver_status (and at every change)
    gripper_period: 0.02          # PC_Gripper (and at once on a change)
    vacuum_hold_threshold: 40000.0  # [Pa] below it, suction on and panel present: VACUUM_LOST
    vacuum_build_time: 1.0        # pump-down allowance after suction on with the panel present
    reopen_backoff_initial: 0.05
    reopen_backoff_max: 2.0
    max_bus_load: 0.7
    can_log_file: ""              # e.g. /tmp/curtainbot_can.blf (.blf, .asc, .log)
    dbc_file: ""                  # empty: share/curtainbot_hydraulics/config/curtainbot.dbc
    robot_config: ""              # empty: share/curtainbot_model/config/robot.yaml
    # Position loops with velocity and force (load-pressure) feed-forward: the board also
    # drives each cylinder's force towards the WBC's (torques allocated to cylinders), with
    # sim.yaml's servo.force_gain. On hard ground (Coulomb friction, sim.yaml's no-slip pass)
    # the stance legs then share the load as planned instead of fighting through the ground,
    # and the pressure feedback damps the arm's hydraulic resonance with the panel (~4.8 Hz):
    # wall_walking dock RMS 0.34 mm and 0.3 mm stance slip, against 16 mm and 34 mm stick-slip
    # with position loops only (no-ROS closed loop). POSITION turns it off.
    force_mode: POSITION_FORCE_FF
