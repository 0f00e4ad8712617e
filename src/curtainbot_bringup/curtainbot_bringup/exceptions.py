"""Exceptions of curtainbot_bringup: one root, subclasses carrying what failed."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from curtainbot_bringup.runner import ProcessExit


class BringupError(Exception):
    """Root of every error raised by curtainbot_bringup."""


class GraphError(BringupError):
    """A graph cannot be started as described: a missing package, executable or parameter
    file, a file that is not a parameter file of its nodes, an unknown node or parameter in
    an override, a value of the wrong type. Raised before any process starts; lists every
    problem found."""

    def __init__(self, problems: list[str] | str) -> None:
        self.problems = [problems] if isinstance(problems, str) else list(problems)
        super().__init__("; ".join(self.problems))


class ProcessExitedError(BringupError):
    """A required process of a running graph exited (the runner stopped the others)."""

    def __init__(self, exit: ProcessExit) -> None:
        self.exit = exit
        self.name = exit.name
        self.returncode = exit.returncode
        super().__init__(exit.describe())


class ScenarioError(GraphError):
    """A scenario's definition is wrong (config/scenarios.yaml): the message names the key."""
