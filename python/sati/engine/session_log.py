"""The JSONL session log: one line per command given to a Session, and its outcome.

``sati replay LOG`` reads it back and gives the same commands to a new session with the same
scene and seed (see :func:`read_log`).
"""

from __future__ import annotations

import json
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
        line = json.dumps({"t": time.time(), "kind": kind, **_plain(data)}, default=str)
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
    return value


class LogError(ValueError):
    """A session log cannot be replayed (the message names the line)."""


def read_log(path: str | Path) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Reads a session log.

    Returns:
        (the session header: scene, seed, ...; the commands in order: {"action", "args"}).

    Raises:
        LogError: the file is missing, not JSONL, or has no session header.
    """
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError as e:
        raise LogError(f"cannot read session log {path}: {e.strerror}") from e
    header: dict[str, Any] | None = None
    commands = []
    for number, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            entry = json.loads(line)
        except json.JSONDecodeError as e:
            raise LogError(f"{path}:{number}: not a JSON line ({e.msg})") from e
        if not isinstance(entry, dict) or "kind" not in entry:
            raise LogError(f"{path}:{number}: not a session log entry")
        if entry["kind"] == "session" and header is None:
            header = entry
        elif entry["kind"] == "command":
            if not isinstance(entry.get("action"), str) or not isinstance(entry.get("args", {}), dict):
                raise LogError(f"{path}:{number}: a command needs 'action' (str) and 'args' (map)")
            commands.append({"action": entry["action"], "args": entry.get("args", {})})
    if header is None:
        raise LogError(f"{path}: no session header line; is this a SATI session log?")
    return header, commands
