"""CurtainBot state estimation: the base state from what the machine measures."""
