"""undo(): reverses the last reversible action by its inverse (pick -> place it back, place or
stack -> pick it up again, push -> push it back, use as a tool -> push the target back)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from sati.engine.actions.base import Action, Outcome, args_dict
from sati.engine.actions.push import push_back
from sati.engine.errors import ActionFailed
from sati.engine.types import State
from sati.engine.verification import AllOf, Pushed

if TYPE_CHECKING:
    from sati.engine.context import ActionContext
    from sati.engine.history import HistoryEntry, Snapshot
    from sati.engine.workspace import Workspace


@dataclass(frozen=True)
class UndoArgs:
    """Undo takes no arguments."""


@dataclass(frozen=True)
class UndoOutcome(Outcome):
    """An undo's outcome: also which entry it reversed and by which action."""

    undoes: HistoryEntry | None = None
    by: tuple[str, dict[str, Any]] | None = None


class Undo(Action):
    """Reverse the last reversible action."""

    name = "undo"
    label = "Undo"
    states = (State.READY, State.TOOLED)
    Args = UndoArgs
    reversible = False
    in_menu = False  # the toolbar's Undo button, in every state the table allows

    def __init__(self, actions: Mapping[str, Action]) -> None:
        self._actions = actions

    def _plan(self, ws: Workspace, state: State) -> tuple[HistoryEntry, Action, Any]:
        last = ws.last_reversible()
        if last is None:
            raise ActionFailed("nothing_to_undo", "there is nothing to undo")
        if last.before.state == State.EXECUTING or state != last.after.state:
            raise ActionFailed("cannot_undo", f"the last {last.action.replace('_', ' ')} cannot be undone "
                                              f"while {state.value}")
        inverse = self._actions[last.action].inverse(last)
        if inverse is None:
            raise ActionFailed("cannot_undo", f"the last {last.action.replace('_', ' ')} cannot be undone")
        action = self._actions[inverse[0]]
        return last, action, action.parse(inverse[1])

    def check(self, ws: Workspace, args: UndoArgs, state: State | None = None) -> None:
        last = ws.last_reversible()
        if last is None:
            raise ActionFailed("nothing_to_undo", "there is nothing to undo")
        if state is not None:
            self._plan(ws, state)

    def feasibility(self, ws: Workspace, ctx: ActionContext, args: UndoArgs) -> tuple[bool, str]:
        last = ws.last_reversible()
        return (True, f"undo {last.action.replace('_', ' ')}") if last else (False, "there is nothing to undo")

    def perform(self, ws: Workspace, ctx: ActionContext, args: UndoArgs, before: Snapshot) -> Outcome:
        last, action, inverse_args = self._plan(ws, before.state)
        outcome = action.perform(ws, ctx, inverse_args, before)
        expectation = outcome.expectation
        was = last.subject_before
        if action.name in ("push", "use_as_tool") and was is not None:
            tolerance = ws.params.verify.undo_position
            known = {o.id for o in before.objects if o.id != was.id}
            push_back(ws, ctx, action.name, was, tolerance, known)
            expectation = AllOf((Pushed(was_moved(last, ws), was.position[0], was.position[1],
                                        frozenset(known), tolerance),))
        return UndoOutcome(outcome.state, outcome.arm, outcome.subject, expectation, outcome.t_hand_obj,
                           undoes=last, by=(action.name, args_dict(inverse_args)))


def was_moved(last: HistoryEntry, ws: Workspace) -> Any:
    """The pushed object as it was after the action being undone (the start of the push back)."""
    subject = last.subject_before
    after = next((o for o in last.after.objects if subject is not None and o.id == subject.id), None)
    return after if after is not None else subject
