"""The supervised-autonomy engine: states, actions, failures, undo (see docs/engine.md)."""

from sati.engine.params import EngineParams, RetryParams
from sati.engine.session import ActionHandle, Session
from sati.engine.types import (
    ACTIONS_BY_STATE,
    ActionError,
    ActionResult,
    Event,
    PerceivedObject,
    State,
)

__all__ = [
    "ACTIONS_BY_STATE", "ActionError", "ActionHandle", "ActionResult", "EngineParams", "Event",
    "PerceivedObject", "RetryParams", "Session", "State",
]
