"""Watching the core process from the engine: whether it is alive (checked at every simulation
step while the robot moves) and, before each action, restarting one that died while idle."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from sati.errors import CoreDied

#: How often the process table is read while the robot moves (s of wall time).
CHECK_PERIOD = 0.05


class CoreWatch:
    """Liveness of a core this process started (a remote core counts as alive: its death shows
    at the next request)."""

    def __init__(self, core: Any) -> None:
        self._core = core
        self._checked = 0.0
        self._alive = True

    def alive(self) -> bool:
        """False once the core's process has exited (read from /proc at most every CHECK_PERIOD)."""
        pid = getattr(self._core, "pid", None)
        if pid is None:
            return not hasattr(self._core, "pid")
        now = time.monotonic()
        if now - self._checked >= CHECK_PERIOD:
            self._checked = now
            self._alive = _running(pid)
        return self._alive

    def ensure(self, motion: Any) -> bool:
        """Before an action: a core that died while the session was idle is restarted now (the
        client restarts it on the next request) and given the robot and the scene again.
        Returns True when it had to be restarted."""
        self._checked = 0.0
        try:
            self._core.request("ping", {}, timeout=10.0)
            restarted = False
        except CoreDied:
            restarted = True  # the client restarted it before saying so
        motion.ensure_robot()  # a new core generation gets the robot, scene and attachments
        self._alive = True
        return restarted


def _running(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] not in ("Z", "X")
