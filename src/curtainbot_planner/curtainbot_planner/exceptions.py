"""Exceptions of the planner: one root, subclasses that carry what failed and when."""

from __future__ import annotations


class PlannerError(Exception):
    """Root of every error raised by curtainbot_planner."""


class PlannerConfigError(PlannerError):
    """The planner configuration is malformed (names the offending key and the valid choices)."""


class InfeasibleGoalError(PlannerError):
    """A goal cannot be planned; `reason` is the human-readable cause sent back to the client."""

    def __init__(self, reason: str, time: float | None = None) -> None:
        super().__init__(reason if time is None else f"{reason} (at t = {time:.2f} s of the plan)")
        self.reason = str(self)
        self.time = time


class UnreachableGoalError(InfeasibleGoalError):
    """A foot or the end-effector target leaves its reachable set somewhere in the plan."""


class UnstablePlanError(InfeasibleGoalError):
    """The plan's centre of mass leaves the support polygon shrunk by the stability margin, or
    fewer than three feet are on the ground."""
