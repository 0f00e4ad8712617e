"""CurtainBot planner: gaits, trunk motion, fixed-point turning and installation tasks.

The core modules (everything except `planner_node` and `conversions`) are plain Python on
numpy and Pinocchio and never import rclpy; `MotionPlanner` is their entry point.
"""
