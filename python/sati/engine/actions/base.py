"""What every action is: its name, the states it is allowed in, its typed arguments, and the
steps the engine takes with it (boundary checks, feasibility, preview, perform, the expected
outcome and its verification, the inverse used by undo).

The concrete actions (``pick.Pick``, ``place.Place``, ...) subclass :class:`Action`; the single
list of them is :data:`sati.engine.actions.registry.REGISTRY`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

from sati.engine.errors import ActionFailed
from sati.engine.motion import PlanningFailed
from sati.engine.poses import Pose
from sati.engine.types import PerceivedObject, State

if TYPE_CHECKING:
    from sati.engine.context import ActionContext
    from sati.engine.history import HistoryEntry, Snapshot
    from sati.engine.verification import Expectation
    from sati.engine.workspace import Workspace


@dataclass(frozen=True)
class ArgField:
    """One argument of an action, as the browser and the boundary check see it.

    Attributes:
        name: the keyword ("id", "x", ...).
        kind: "id" (an object id), "number" (a finite float, m or rad) or "orientation"
            (the integer 0 or 1).
        required: whether it must be given; else ``default`` is used.
        default: the value when absent.
        doc: what it means, with its unit.
    """

    name: str
    kind: str
    required: bool = True
    default: Any = None
    doc: str = ""


@dataclass(frozen=True)
class Outcome:
    """What ``perform`` did, for the session and the history.

    Attributes:
        state: the resting state after the action (ready or tooled).
        arm: the arm that acted.
        subject: the object the action moved, as it was before (for undo).
        t_hand_obj: for a pick, the object's pose in the hand at the grasp.
        expectation: what the camera should see now (checked by ``verify``).
    """

    state: State
    arm: str | None
    subject: PerceivedObject | None
    expectation: Expectation | None
    t_hand_obj: Pose | None = None


def show(value: Any) -> str:
    """A value as an operator message shows it: numbers with a few digits, strings short."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return "NaN" if math.isnan(value) else ("infinity" if value > 0 else "-infinity") if math.isinf(value) \
            else f"{value:.4g}"
    if isinstance(value, int):
        text = str(value)
        return text if len(text) <= 12 else f"{float(value):.4g}"
    if isinstance(value, str):
        return repr(value if len(value) <= 30 else value[:27] + "...")
    return f"a {type(value).__name__}"


def show_xy(x: float, y: float) -> str:
    """A target point in a message: centimetre precision, any magnitude kept short."""
    def one(v: float) -> str:
        return f"{v:.2f}" if math.isfinite(v) and abs(v) < 1e3 else show(float(v))
    return f"({one(x)}, {one(y)})"


def parse_field(spec: ArgField, raw: dict[str, Any], action: str) -> Any:
    """The value of one argument, typed, or ActionFailed("invalid_argument") saying why."""
    value = raw.get(spec.name)
    if value is None:
        if spec.required:
            raise ActionFailed("invalid_argument", f"{action.replace('_', ' ')} needs {spec.name}")
        return spec.default
    if spec.kind == "id":
        if not isinstance(value, str) or not value or len(value) > 64:
            raise ActionFailed("invalid_argument", f"{spec.name} must be an object id, got {show(value)}")
        return value
    if spec.kind == "orientation":
        if isinstance(value, bool) or not isinstance(value, int) or value not in (0, 1):
            raise ActionFailed("invalid_argument",
                               f"{spec.name} must be 0 (aligned) or 1 (turned 90°), got {show(value)}")
        return int(value)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ActionFailed("invalid_argument", f"{spec.name} must be a finite number, got {show(value)}")
    return float(value)


class Action:
    """One action of the paper's repertoire. Subclasses set the class attributes and override
    the steps they need; ``Args`` is a frozen dataclass whose fields match ``fields``.

    The session calls, in order: :meth:`parse` and :meth:`check` at the boundary (no motion,
    no perception), :meth:`perform` on the worker, re-perceives, then :meth:`verify`.
    """

    name: ClassVar[str]
    label: ClassVar[str]                 #: the operator's word for it ("Use as a tool")
    states: ClassVar[tuple[State, ...]]  #: resting states in which it may start
    fields: ClassVar[tuple[ArgField, ...]] = ()
    Args: ClassVar[type]
    reversible: ClassVar[bool] = True    #: undo can reverse it
    needs_object: ClassVar[str | None] = None  #: the field a clicked object fills in, if any
    in_menu: ClassVar[bool] = True       #: offered in an object's context menu (else the toolbar only)
    #: the argument a menu entry needs filled to ask about feasibility (besides the object)
    menu_args: ClassVar[dict[str, Any]] = {}

    # -- the boundary ----------------------------------------------------------------------------

    def parse(self, raw: dict[str, Any]) -> Any:
        """Typed, frozen arguments. Raises ActionFailed("invalid_argument") naming the field."""
        unknown = sorted(set(raw) - {f.name for f in self.fields})
        if unknown:
            raise ActionFailed("invalid_argument", f"{self.name.replace('_', ' ')} takes no argument "
                                                   f"{show(unknown[0])}")
        return self.Args(**{f.name: parse_field(f, raw, self.name) for f in self.fields})

    def check(self, ws: Workspace, args: Any) -> None:
        """Checks that need no planning (ids known, targets on the table and free). Raises
        ActionFailed with the exact code."""

    def check_subject(self, ws: Workspace, object_id: str) -> None:
        """The checks of the object a menu was opened on, before the target is chosen."""
        if not isinstance(object_id, str):
            raise ActionFailed("invalid_argument", f"an object id must be a string, got {show(object_id)}")
        ws.object(object_id)

    # -- planning without motion ------------------------------------------------------------------

    def feasibility(self, ws: Workspace, ctx: ActionContext, args: Any) -> tuple[bool, str]:
        """(True, a short note) when the action can be done now, else (False, why)."""
        return True, ""

    def preview(self, ws: Workspace, ctx: ActionContext, args: Any) -> list[Any]:
        """The first joint-space motion the action would make (planned, not executed)."""
        return []

    # -- doing it ------------------------------------------------------------------------------

    def perform(self, ws: Workspace, ctx: ActionContext, args: Any, before: Snapshot) -> Outcome:
        """Runs the action to its end. Raises ActionFailed, Interrupted or CoreError."""
        raise NotImplementedError

    def verify(self, ws: Workspace, outcome: Outcome) -> None:
        """Compares what the camera saw after the action with the expected outcome. Raises
        ActionFailed("outcome_mismatch") saying, in words, what was seen."""
        if outcome.expectation is not None:
            outcome.expectation.check(ws)

    def inverse(self, entry: HistoryEntry) -> tuple[str, dict[str, Any]] | None:
        """The action (name, raw args) that reverses a history entry of this action."""
        return None

    def revert(self, ws: Workspace, ctx: ActionContext, args: Any, before: Snapshot) -> None:
        """After this action was stopped by undo (the robot at ready): put back what it did."""

    # -- description ----------------------------------------------------------------------------

    def describe(self) -> dict[str, Any]:
        """The action as the browser's handshake carries it."""
        return {"name": self.name, "label": self.label, "states": [s.value for s in self.states],
                "reversible": self.reversible, "needs_object": self.needs_object, "in_menu": self.in_menu,
                "menu_args": dict(self.menu_args),
                "args": [{"name": f.name, "kind": f.kind, "required": f.required, "doc": f.doc}
                         for f in self.fields]}


def args_dict(args: Any) -> dict[str, Any]:
    """Typed arguments back to the plain keyword form (for the log and the history)."""
    return dataclasses.asdict(args) if dataclasses.is_dataclass(args) else dict(args or {})


def first_motion(ws: Workspace, sides: tuple[str, ...], goal: Pose, what: str) -> list[Any]:
    """The first joint-space plan of one of ``sides`` to ``goal`` (for a preview)."""
    now = ws.robot.joint_state()
    ws.motion.sync_scene(ws.world)
    for side in sides:
        try:
            return [ws.motion.plan_to_pose(side, goal, now)]
        except PlanningFailed:
            continue
    raise ActionFailed("unreachable", f"no motion found {what}")
