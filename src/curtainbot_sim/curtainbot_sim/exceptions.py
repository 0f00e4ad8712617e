"""Errors of the simulated machine."""


class SimError(Exception):
    """Base of the simulation's errors."""


class SimConfigError(SimError):
    """config/sim.yaml or a scenario is malformed or out of range."""


class SceneError(SimError):
    """The MuJoCo scene cannot be built (e.g. a fixture without a target)."""
