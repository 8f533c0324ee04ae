"""The JSONL session log: one line per command given to a Session, its outcome, and every
refused command.

Each session starts with a ``session`` line; a path used again is appended to, so a file may
hold several sessions, and :func:`read_log` returns one of them (the last by default): its
commands are never mixed with another session's. Lines are strict JSON: a number that is not
finite (NaN, infinity) is written as the string "NaN", "Infinity" or "-Infinity".

``sati replay LOG`` reads it back and gives the same commands to a new session with the same
scene and seed.
"""

from __future__ import annotations

import json
import math
import threading
import time
from dataclasses import asdict, is_dataclass
from pathlib import Path
from typing import IO, Any

LOG_VERSION = 1


class SessionLog:
    """Appends JSON lines to a file; thread-safe. A None path logs nothing."""

    def __init__(self, path: str | Path | None, header: dict[str, Any]) -> None:
        self.path = Path(path) if path is not None else None
        self._file: IO[str] | None = None
        self._lock = threading.Lock()
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._file = self.path.open("a", encoding="utf-8")
            self.write("session", version=LOG_VERSION, **header)

    def write(self, kind: str, **data: Any) -> None:
        if self._file is None:
            return
        line = json.dumps({"t": time.time(), "kind": kind, **_plain(data)}, default=str, allow_nan=False)
        with self._lock:
            self._file.write(line + "\n")
            self._file.flush()

    def close(self) -> None:
        with self._lock:
            if self._file is not None:
                self._file.close()
                self._file = None


def _plain(value: Any) -> Any:
    if is_dataclass(value) and not isinstance(value, type):
        return _plain(asdict(value))
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if hasattr(value, "value") and hasattr(value, "name"):  # enums
        return value.value
    if isinstance(value, float) and not math.isfinite(value):
        return "NaN" if math.isnan(value) else "Infinity" if value > 0 else "-Infinity"
    return value


class LogError(ValueError):
    """A session log cannot be replayed (the message names the line)."""


def read_log(path: str | Path, session: int = -1) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Reads one session of a session log.

    Args:
        session: which session of the file (0 the first, -1 the last).

    Returns:
        (the session header: scene, seed, ...; its commands in order: {"action", "args"};
        a scene reset is the command {"action": "reset_scene", "args": {}}).

    Raises:
        LogError: the file is missing, not JSONL, has no session header, or has no such session.
    """
    sessions = read_sessions(path)
    try:
        return sessions[session]
    except IndexError:
        raise LogError(f"{path}: there is no session {session}; the file has {len(sessions)}") from None


def read_sessions(path: str | Path) -> list[tuple[dict[str, Any], list[dict[str, Any]]]]:
    """Every session of a session log, in order: (header, commands) each (see read_log)."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError as e:
        raise LogError(f"cannot read session log {path}: {e.strerror}") from e
    sessions: list[tuple[dict[str, Any], list[dict[str, Any]]]] = []
    for number, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            entry = json.loads(line)
        except json.JSONDecodeError as e:
            raise LogError(f"{path}:{number}: not a JSON line ({e.msg})") from e
        if not isinstance(entry, dict) or "kind" not in entry:
            raise LogError(f"{path}:{number}: not a session log entry")
        if entry["kind"] == "session":
            sessions.append((entry, []))
        elif not sessions:
            raise LogError(f"{path}:{number}: a {entry['kind']} line before any session header line")
        elif entry["kind"] == "command":
            if not isinstance(entry.get("action"), str) or not isinstance(entry.get("args", {}), dict):
                raise LogError(f"{path}:{number}: a command needs 'action' (str) and 'args' (map)")
            sessions[-1][1].append({"action": entry["action"], "args": entry.get("args", {})})
        elif entry["kind"] == "reset":
            sessions[-1][1].append({"action": "reset_scene", "args": {}})
    if not sessions:
        raise LogError(f"{path}: no session header line; is this a SATI session log?")
    return sessions
