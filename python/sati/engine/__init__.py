"""The supervised-autonomy engine: states, actions, failures, undo (see docs/engine.md)."""

from sati.engine.actions.registry import ACTIONS, REGISTRY, actions_by_state
from sati.engine.params import EngineParams, RetryParams
from sati.engine.session import ActionHandle, Session
from sati.engine.types import ActionError, ActionResult, Event, PerceivedObject, State
from sati.engine.verify_params import VerifyParams

#: The actions valid in each state (derived from the registry).
ACTIONS_BY_STATE = actions_by_state()

__all__ = [
    "ACTIONS", "ACTIONS_BY_STATE", "REGISTRY", "ActionError", "ActionHandle", "ActionResult", "EngineParams",
    "Event", "PerceivedObject", "RetryParams", "Session", "State", "VerifyParams", "actions_by_state",
]
