"""The UI channel's browser -> server messages and their validation.

Every text frame from a browser is one JSON object ``{"type": ..., ...}``. :data:`SCHEMAS`
lists each type's fields; :func:`parse` returns a :class:`Message` or raises
:class:`MessageError` with a reason a person understands. The server logs the reason and
ignores the message: nothing a browser sends can crash or wedge it.

Server -> browser messages are documented in ``docs/gui.md``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

from sati.engine.actions.registry import REGISTRY
from sati.tasks.panel import COMMANDS as TASK_COMMANDS

#: Version of the UI channel; a browser that says another is refused with a clear message.
PROTOCOL_VERSION = 1

#: Largest text frame accepted from a browser (bytes).
MAX_MESSAGE_BYTES = 16 * 1024

#: Longest string field accepted (characters).
MAX_STRING = 200

#: Action names and their argument fields: name -> (kind, required), from the engine's action
#: registry (the one list of actions), plus "stop".
ACTION_ARGS: dict[str, dict[str, tuple[str, bool]]] = {
    **{a.name: {f.name: (f.kind, f.required) for f in a.fields} for a in REGISTRY.values()},
    "stop": {},
}

#: Largest timestamp accepted (ms): ``performance.now()`` of a page open for ~300 years.
MAX_TIMESTAMP_MS = 1e13

#: Message type -> its fields: name -> (kind, required). Kinds: "int", "number", "bool",
#: "timestamp" (finite, 0 <= t < MAX_TIMESTAMP_MS), "fraction" (MIN_SPEED_SCALING..1),
#: "id" (short string), "action" (a key of ACTION_ARGS), "args" (checked per action).
SCHEMAS: dict[str, dict[str, tuple[str, bool]]] = {
    "hello": {"protocol": ("int", True)},
    "take_control": {},
    "menu": {"object_id": ("id", True), "request_id": ("int", False)},
    "feasibility": {"action": ("action", True), "args": ("args", True), "request_id": ("int", False)},
    "preview": {"action": ("action", True), "args": ("args", True), "request_id": ("int", False)},
    "action": {"action": ("action", True), "args": ("args", True), "request_id": ("int", False),
               "plan": ("id", False)},
    "perceive": {},
    "reset_scene": {},
    "ping": {"t": ("timestamp", False)},
    "speed": {"scaling": ("fraction", True)},
    "task": {"command": ("task_command", True), "goal": ("goal", False), "request_id": ("int", False)},
}

#: Message types that need the control token (the others any viewer may send).
CONTROL_TYPES = frozenset({"action", "perceive", "reset_scene", "speed", "task"})

#: The slowest speed setting the operator may choose (fraction of full speed).
MIN_SPEED_SCALING = 0.05


class MessageError(ValueError):
    """A browser message was refused; the message says why."""


@dataclass(frozen=True)
class Message:
    """One validated browser message."""

    type: str
    fields: dict[str, Any]

    def get(self, name: str, default: Any = None) -> Any:
        """A field's value, or ``default`` when absent."""
        return self.fields.get(name, default)


def parse(raw: str | bytes) -> Message:
    """Decodes and validates one text frame.

    Raises:
        MessageError: not JSON, not an object, unknown type, unknown / missing / mistyped field.
    """
    if isinstance(raw, bytes):
        raise MessageError("binary frames are not accepted from the browser")
    if len(raw) > MAX_MESSAGE_BYTES:
        raise MessageError(f"message of {len(raw)} bytes exceeds {MAX_MESSAGE_BYTES}")
    try:
        data = json.loads(raw, parse_constant=_reject_constant)
    except (ValueError, RecursionError) as e:
        raise MessageError(f"not JSON: {e}") from None
    if not isinstance(data, dict):
        raise MessageError(f"expected a JSON object, got {type(data).__name__}")
    kind = data.get("type")
    if not isinstance(kind, str) or kind not in SCHEMAS:
        raise MessageError(f"unknown message type {str(kind)[:40]!r}")
    fields = {k: v for k, v in data.items() if k != "type"}
    _check_fields(fields, SCHEMAS[kind], kind)
    if "args" in SCHEMAS[kind]:
        _check_fields(fields["args"], ACTION_ARGS[fields["action"]], f"{kind} {fields['action']}")
    return Message(kind, fields)


def _reject_constant(name: str) -> None:
    raise ValueError(f"{name} is not a number")


def _check_fields(fields: Any, schema: dict[str, tuple[str, bool]], where: str) -> None:
    if not isinstance(fields, dict):
        raise MessageError(f"{where}: expected an object")
    for name in fields:
        if name not in schema:
            raise MessageError(f"{where}: unknown field {str(name)[:40]!r}")
    for name, (kind, required) in schema.items():
        if name not in fields:
            if required:
                raise MessageError(f"{where}: missing field {name!r}")
            continue
        problem = _check_value(fields[name], kind)
        if problem:
            raise MessageError(f"{where}: field {name!r} {problem}")


def _check_value(value: Any, kind: str) -> str | None:
    is_number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if kind == "int":
        return None if isinstance(value, int) and not isinstance(value, bool) and abs(value) < 2**53 else "must be an integer"
    if kind == "number":
        return None if is_number and math.isfinite(value) and abs(value) < 1e6 else "must be a finite number"
    if kind == "timestamp":
        return None if is_number and math.isfinite(value) and 0 <= value < MAX_TIMESTAMP_MS else \
            "must be a time in ms since the page opened"
    if kind == "fraction":
        return None if is_number and MIN_SPEED_SCALING <= value <= 1 else \
            f"must be a number from {MIN_SPEED_SCALING} to 1"
    if kind == "bool":
        return None if isinstance(value, bool) else "must be true or false"
    if kind == "id":
        return None if isinstance(value, str) and 0 < len(value) <= MAX_STRING else "must be a non-empty short string"
    if kind == "orientation":
        return None if value in (0, 1) and not isinstance(value, bool) else "must be 0 or 1"
    if kind == "action":
        return None if isinstance(value, str) and value in ACTION_ARGS else "must be one of " + ", ".join(ACTION_ARGS)
    if kind == "task_command":  # the task panel (sati.tasks.panel) checks the goal itself
        return None if value in TASK_COMMANDS else "must be one of " + ", ".join(TASK_COMMANDS)
    if kind == "goal":
        return None if isinstance(value, dict) else "must be an object"
    if kind == "args":
        return None if isinstance(value, dict) else "must be an object"
    raise AssertionError(f"unknown field kind {kind}")  # a broken schema, not bad input
