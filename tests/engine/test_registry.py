"""The action registry is the one list of actions: the state table, argument validation, the
history's reversibility, the GUI's menus and what the browser is told all come from it."""

from __future__ import annotations

import pytest

from sati.engine import ACTIONS_BY_STATE, REGISTRY, State
from sati.engine.actions.registry import describe, reversible
from sati.engine.errors import ActionFailed
from sati.gui.messages import ACTION_ARGS
from sati.gui.session_bridge import MENU_CHECKS


def test_every_action_is_one_object_with_typed_frozen_args() -> None:
    assert list(REGISTRY) == ["pick", "push", "place", "stack", "use_as_tool", "undo"]
    args = REGISTRY["push"].parse({"id": "obj-1", "x": 1, "y": 0.5})
    assert (args.id, args.x, args.y, args.yaw) == ("obj-1", 1.0, 0.5, None)
    assert isinstance(args.x, float)
    with pytest.raises(AttributeError):
        args.x = 2.0  # type: ignore[misc]
    with pytest.raises(ActionFailed) as bad:
        REGISTRY["stack"].parse({"on_id": "obj-2", "orientation": True})
    assert bad.value.code == "invalid_argument"


def test_the_state_table_the_gui_and_the_handshake_derive_from_the_registry() -> None:
    assert ACTIONS_BY_STATE[State.READY] == ("pick", "push", "undo")
    assert ACTIONS_BY_STATE[State.TOOLED] == ("place", "stack", "use_as_tool", "undo")
    assert ACTIONS_BY_STATE[State.EXECUTING] == ("stop", "undo")
    assert set(ACTION_ARGS) == set(REGISTRY) | {"stop"}
    for name, action in REGISTRY.items():
        assert ACTION_ARGS[name] == {f.name: (f.kind, f.required) for f in action.fields}
    assert {s: [n for n, _ in items] for s, items in MENU_CHECKS.items()} == \
        {"ready": ["pick", "push"], "tooled": ["place", "stack", "use_as_tool"], "executing": ["stop", "undo"]}
    stack_question = dict(MENU_CHECKS["tooled"])["stack"]
    assert stack_question is not None and stack_question("obj-3") == {"on_id": "obj-3", "orientation": 0}
    told = describe()
    assert told["by_state"] == {s.value: list(n) for s, n in ACTIONS_BY_STATE.items()}
    assert told["menus"] == {s: [n for n, _ in items] for s, items in MENU_CHECKS.items()}
    assert [a["label"] for a in told["actions"]] == ["Pick", "Push", "Place", "Stack", "Use as a tool", "Undo"]
    assert [reversible(n) for n in REGISTRY] == [True, True, True, True, True, False]
