"""CurtainBot's simulated machine: MuJoCo behind the simulated motion controller on the mock CAN bus."""
