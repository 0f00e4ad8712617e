"""Exceptions of the whole-body controller: one root, subclasses carrying what failed."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from curtainbot_wbc.plausibility import Rejection


class WbcError(Exception):
    """Root of every error raised by curtainbot_wbc."""


class WbcConfigError(WbcError):
    """wbc.yaml is malformed (names the offending key and the valid choices)."""


class InvalidInputError(WbcError):
    """A state or target is non-finite, wrongly sized or out of range."""


class ImplausibleInputError(InvalidInputError):
    """A well-formed target outside a plausibility limit; carries the typed Rejection."""

    def __init__(self, rejection: Rejection) -> None:
        super().__init__(str(rejection))
        self.rejection = rejection


class SolverError(WbcError):
    """The QP backend failed on a level; carries the level and the backend's status."""

    def __init__(self, message: str, level: int, status: str) -> None:
        super().__init__(message)
        self.level = level
        self.status = status
