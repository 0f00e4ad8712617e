rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    recorded_with: curtainbot_bags
  duration:
    nanoseconds: 28067889154
  files:
  - duration:
      nanoseconds: 28067889154
    message_count: 2929
    path: standing_sensors.mcap
    starting_time:
      nanoseconds_since_epoch: 1798063836975865891
  message_count: 2929
  relative_file_paths:
  - standing_sensors.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1798063836975865891
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 1501
    topic_metadata:
      name: /clock
      offered_qos_profiles: []
      serialization_format: cdr
      type: rosgraph_msgs/msg/Clock
      type_description_hash: 
        RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564
  - message_count: 677
    topic_metadata:
      name: /joint_states
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/JointState
      type_description_hash: 
        RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
  - message_count: 601
    topic_metadata:
      name: /imu/data
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/Imu
      type_description_hash: 
        RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b
  - message_count: 150
    topic_metadata:
      name: /base_state
      offered_qos_profiles: []
      serialization_format: cdr
      type: nav_msgs/msg/Odometry
      type_description_hash: 
        RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0
  version: 9
