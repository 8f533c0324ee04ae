"""The engine's event stream: subscribers get every Event, from the thread that emits it."""

from __future__ import annotations

import logging
import threading
from collections import deque
from collections.abc import Callable

from sati.engine.types import Event

_log = logging.getLogger("sati.engine")

Subscriber = Callable[[Event], None]


class EventBus:
    """Fan-out of events to subscribers, with a bounded backlog for late joiners."""

    def __init__(self, backlog: int = 500) -> None:
        self._subscribers: list[Subscriber] = []
        self._backlog: deque[Event] = deque(maxlen=backlog)
        self._lock = threading.Lock()

    def subscribe(self, callback: Subscriber) -> Callable[[], None]:
        """Adds a subscriber; returns a function that removes it."""
        with self._lock:
            self._subscribers.append(callback)

        def unsubscribe() -> None:
            with self._lock:
                if callback in self._subscribers:
                    self._subscribers.remove(callback)

        return unsubscribe

    def emit(self, kind: str, **data: object) -> Event:
        """Sends an event to every subscriber; a subscriber that raises is logged, not fatal."""
        event = Event(kind, dict(data))
        with self._lock:
            self._backlog.append(event)
            subscribers = list(self._subscribers)
        for callback in subscribers:
            try:
                callback(event)
            except Exception:  # noqa: BLE001 -- a broken subscriber must not break the robot
                _log.exception("event subscriber %r failed on %s", callback, kind)
        return event

    def log(self, level: str, message: str) -> None:
        """Emits a "log" event and writes it to the Python log. "debug" goes to the Python log
        only: details (link names, ids, path fractions) are not for the operator."""
        getattr(_log, "warning" if level == "warning" else level)("%s", message)
        if level != "debug":
            self.emit("log", level=level, message=message)

    def backlog(self) -> list[Event]:
        """The most recent events, oldest first."""
        with self._lock:
            return list(self._backlog)
