"""Graph checks every CurtainBot node uses: one node per name (unique_name), one source per
command input (source_monitor, over the ROS-free source_episodes)."""
