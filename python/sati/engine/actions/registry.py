"""The single list of actions. The state table, argument validation, the history's
reversibility, the GUI's menus and the browser's action lists all derive from it."""

from __future__ import annotations

from typing import Any

from sati.engine.actions.base import Action
from sati.engine.actions.pick import Pick
from sati.engine.actions.place import Place, Stack
from sati.engine.actions.push import Push, UseAsTool
from sati.engine.actions.undo import Undo
from sati.engine.types import State

#: Controls that are not actions: what the operator may do while an action runs.
WHILE_EXECUTING: tuple[str, ...] = ("stop", "undo")

REGISTRY: dict[str, Action] = {}
REGISTRY.update({a.name: a for a in (Pick(), Push(), Place(), Stack(), UseAsTool(), Undo(REGISTRY))})

#: Action names, in menu order.
ACTIONS: tuple[str, ...] = tuple(REGISTRY)


def actions_by_state() -> dict[State, tuple[str, ...]]:
    """The actions valid in each state (executing: the controls)."""
    table = {state: tuple(a.name for a in REGISTRY.values() if state in a.states)
             for state in (State.READY, State.TOOLED)}
    table[State.EXECUTING] = WHILE_EXECUTING
    return table


def menus() -> dict[State, tuple[str, ...]]:
    """What an object's context menu offers in each state: the state's actions that are in
    menus (undo is on the toolbar); while executing, the controls."""
    return {state: names if state == State.EXECUTING else tuple(n for n in names if REGISTRY[n].in_menu)
            for state, names in actions_by_state().items()}


def reversible(name: str) -> bool:
    """Whether undo can reverse an action of this name."""
    action = REGISTRY.get(name)
    return action is not None and action.reversible


def describe() -> dict[str, Any]:
    """The registry as the browser's handshake carries it."""
    return {"actions": [a.describe() for a in REGISTRY.values()],
            "by_state": {s.value: list(names) for s, names in actions_by_state().items()},
            "menus": {s.value: list(names) for s, names in menus().items()}}
