"""What the planner hands out: steps (concrete engine actions), and a plan of them."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from sati.tasks.layout import Layout, Placed


@dataclass(frozen=True)
class Step:
    """One engine action of a plan.

    Attributes:
        action: "pick", "place" or "stack" (an engine action name).
        args: its arguments, as ``Session.start(action, **args)`` takes them.
        arm: "left" or "right", the arm expected to act (None: the engine chooses).
        object_id: the object this step moves.
        reason: why, in plain words with object names ("the red box is on the blue box").
        expect: where the object should be after the step (None for a pick: in the hand).
    """

    action: str
    args: dict[str, Any]
    arm: str | None
    object_id: str
    reason: str
    expect: Placed | None = None

    def describe(self, layout: Layout) -> str:
        """The step as the operator reads it: "pick red box (left arm)"."""
        name = layout.name(self.object_id)
        arm = f" ({self.arm} arm)" if self.arm else ""
        if self.action == "pick":
            return f"pick {name}{arm}"
        if self.action == "stack":
            return f"stack {name} on {layout.name(self.args['on_id'])}{arm}"
        return f"place {name} at ({self.args['x']:.2f}, {self.args['y']:.2f}){arm}"

    def as_dict(self, layout: Layout) -> dict[str, Any]:
        expect = None if self.expect is None else {"x": self.expect.x, "y": self.expect.y, "z": self.expect.z,
                                                  "yaw": self.expect.yaw}
        return {"action": self.action, "args": dict(self.args), "arm": self.arm, "object_id": self.object_id,
                "reason": self.reason, "text": self.describe(layout), "expect": expect}


@dataclass(frozen=True)
class Plan:
    """A proposed sequence for a goal, or why there is none.

    Attributes:
        steps: the actions in order (empty when the goal holds already or cannot be reached).
        feasible: whether the goal can be reached by these steps.
        reason: why not (plain words, object names), or a one-line summary.
        start: the layout the plan starts from (what was perceived).
        layouts: the expected layout after each step (the GUI's ghosts of intermediate states).
        checks: feasibility checks asked of the engine while planning (cache misses).
    """

    steps: tuple[Step, ...]
    feasible: bool
    reason: str
    start: Layout
    layouts: tuple[Layout, ...] = field(default=())
    checks: int = 0

    @property
    def done(self) -> bool:
        """The goal holds already: nothing to do."""
        return self.feasible and not self.steps

    def as_dict(self, names: Layout | None = None) -> dict[str, Any]:
        """The plan as a map; steps named from ``names`` (default: the start, which lacks an
        object held in the hand)."""
        return {"feasible": self.feasible, "reason": self.reason,
                "steps": [s.as_dict(names or self.start) for s in self.steps]}
