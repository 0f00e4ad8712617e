"""CurtainBot hydraulics driver: joint commands to the 30 cylinders over CAN.

The CAN codec, the mapping, the `hydraulics_driver` node and the simulated motion
controller are built in the hydraulics issue (#5); the package exists now so that the
workspace layout, dependencies and builds are settled.
"""
