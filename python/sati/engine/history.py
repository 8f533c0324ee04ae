"""The record of actions: what each did, from which state to which, and whether it was undone."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from sati.engine.poses import Pose
from sati.engine.types import ActionResult, PerceivedObject, State


@dataclass(frozen=True)
class Snapshot:
    """The engine's state at one moment: resting state, objects on the table, the held object."""

    state: State
    objects: tuple[PerceivedObject, ...]
    held: PerceivedObject | None


@dataclass
class HistoryEntry:
    """One action as it happened.

    Attributes:
        action, args: what was asked.
        result: the outcome.
        before, after: the snapshots around it.
        subject: the object the action moved (picked, placed, pushed, the tool's target).
        subject_before: that object as it was before the action (for undo).
        t_hand_obj: for pick: the object's pose in the hand at the grasp.
        undone: set when a later undo reversed this entry.
        undoable: the action is one that undo can reverse (its Action.reversible, recorded when
            the entry was made).
    """

    action: str
    args: dict[str, Any]
    result: ActionResult
    before: Snapshot
    after: Snapshot
    subject: str | None = None
    subject_before: PerceivedObject | None = None
    t_hand_obj: Pose | None = None
    undone: bool = False
    extra: dict[str, Any] = field(default_factory=dict)
    undoable: bool = False

    @property
    def reversible(self) -> bool:
        """Whether undo may reverse this entry now: a success of an undoable action, not undone."""
        return self.result.ok and not self.undone and self.undoable
