"""The log panel's story of the actions: one line when an action starts, one with its outcome.

The engine writes log events as it works (retries, recoveries) and repeats an action's failure
as a log line and an error event. The operator wants the story instead: what was asked, how it
ended and how long it took, each failure once, retries folded into one line, and their own Stop
or Undo told as what they asked for rather than as a failure.

:class:`ActionStory` turns the engine's event stream into that story. It is pure (no I/O): each
call returns the log lines to show, as :class:`LogLine` values; the bridge sends them.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

#: Error codes that mean "the operator asked for this": told as info, no error window.
OPERATOR_CODES = frozenset({"interrupted", "undone", "stopped"})

#: Lines differing only in numbers and bracketed detail are one line repeated (a retry).
_FOLD_NOISE = re.compile(r"\([^)]*\)|\d+(\.\d+)?")


@dataclass(frozen=True)
class LogLine:
    """One line of the log panel.

    Attributes:
        level: "info", "warning" or "error".
        message: plain words for the operator.
        replaces: True when this line stands for the previous one (a repeat, counted).
    """

    level: str
    message: str
    replaces: bool = False


def is_operator_outcome(result: dict | None) -> bool:
    """Whether a failed result only says that the operator stopped or undid the action."""
    error = (result or {}).get("error") or {}
    return error.get("code") in OPERATOR_CODES


class ActionStory:
    """Builds the log lines from engine events.

    Args:
        name_of: an object's display name from its id (the id itself when unknown).
        held_name: the name of the object in the hand now, or None.
        last_done: the action the next Undo would revert, or None.
    """

    def __init__(self, name_of: Callable[[str], str], held_name: Callable[[], str | None],
                 last_done: Callable[[], str | None]) -> None:
        self._name_of = name_of
        self._held_name = held_name
        self._last_done = last_done
        self._pending: LogLine | None = None  #: the last engine line, held back one event
        self._fold_key: str | None = None
        self._fold_count = 0
        self._titles: list[str] = []  #: titles of the actions started and not yet finished

    def describe(self, action: str, args: dict[str, Any]) -> str:
        """An action in plain words, e.g. "Stack red cube on blue box (turned 90°)"."""
        name = self._name_of
        held = self._held_name() or "the held object"
        if action == "pick":
            return f"Pick {name(args.get('id', '?'))}"
        if action == "push":
            return f"Push {name(args.get('id', '?'))}"
        if action == "place":
            return f"Place {held}"
        if action == "stack":
            turn = " (turned 90°)" if args.get("orientation") == 1 else ""
            return f"Stack {held} on {name(args.get('on_id', '?'))}{turn}"
        if action == "use_as_tool":
            return f"Push {name(args.get('target_id', '?'))} with {held}"
        if action == "undo":
            last = self._last_done()
            return f"Undo the {last.replace('_', ' ')}" if last else "Undo"
        return action.replace("_", " ").capitalize()

    def engine_line(self, level: str, message: str) -> list[LogLine]:
        """An engine log event: held back one event (it may repeat the outcome that follows)."""
        out = self._flush()
        self._pending = LogLine(level, message)
        return out

    def started(self, action: str, args: dict[str, Any]) -> list[LogLine]:
        """An action started: the line that says so."""
        title = self.describe(action, args)
        self._titles.append(title)
        return [*self._flush(), *self._emit(LogLine("info", f"{title}: started"))]

    def finished(self, action: str, result: dict[str, Any]) -> list[LogLine]:
        """An action ended: its outcome line, with the time taken (s)."""
        error = result.get("error") or {}
        message = str(error.get("message") or "")
        pending, self._pending = self._pending, None
        out: list[LogLine] = []
        if pending is not None and not (message and message in pending.message):
            out += self._emit(pending)
        title = self._titles.pop() if self._titles else self.describe(action, result.get("args") or {})
        seconds = float((result.get("timings") or {}).get("total_s") or 0.0)
        took = f" in {seconds:.1f} s" if seconds > 0 else ""
        if result.get("ok"):
            attempts = int(result.get("attempts") or 0)
            retried = f" (after {attempts} attempts)" if attempts > 1 else ""
            out += self._emit(LogLine("info", f"{title}: done{took}{retried}"))
        elif error.get("code") == "undone":
            out += self._emit(LogLine("info", f"{title}: undone as you asked{took}"))
        elif error.get("code") in OPERATOR_CODES:
            out += self._emit(LogLine("info", f"{title}: stopped as you asked{took}"))
        else:
            out += self._emit(LogLine("error", f"{title}: failed{took}: {message or 'no reason given'}"))
        return out

    def flush(self) -> list[LogLine]:
        """Lines held back, for events that are not part of an action's story."""
        return self._flush()

    def _flush(self) -> list[LogLine]:
        pending, self._pending = self._pending, None
        return self._emit(pending) if pending is not None else []

    def _emit(self, line: LogLine) -> list[LogLine]:
        key = f"{line.level}:{_FOLD_NOISE.sub('', line.message)}"
        if key == self._fold_key:
            self._fold_count += 1
            return [LogLine(line.level, f"{line.message} (×{self._fold_count})", replaces=True)]
        self._fold_key, self._fold_count = key, 1
        return [line]
