"""Failures inside the engine. Each becomes an ActionResult error and an "error" event."""

from __future__ import annotations


class ActionFailed(Exception):
    """An action cannot be done or could not be completed; nothing more will be attempted.

    Attributes:
        code: machine-readable reason ("unreachable", "target_occupied", "grasp_failed", ...).
        message: a sentence a person understands ("green cylinder is out of reach of both arms").
    """

    def __init__(self, code: str, message: str) -> None:
        super().__init__(message)
        self.code = code
        self.message = message


class Interrupted(Exception):
    """The operator stopped the motion (Stop or Undo during execution)."""
