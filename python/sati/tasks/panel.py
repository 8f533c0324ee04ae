"""The task panel's server side: what the GUI's suggestions and goal panel ask, answered from
the task layer. Independent of the web server: ``handle`` takes a command map and returns the
reply map (the GUI bridge calls it off its event loop; it may block while planning).

Commands (``{"command": ..., ...}``):
  - ``suggest`` -> ``{"type": "suggestions", "items": [Suggestion as map, ...]}``
  - ``goal`` with ``"goal": <goal spec>`` (sati.tasks.goal_spec) -> the task (plan shown, nothing moves)
  - ``confirm_step`` / ``confirm_all`` -> runs the next step / the whole sequence (returns at once;
    progress comes as ``task`` events)
  - ``stop``, ``undo`` -> the task after stopping / undoing; ``cancel`` -> forgets the goal
Every reply that shows the task is ``{"type": "task", ...TaskRunner.as_dict(), "ghosts": [...]}``.
A refused command replies ``{"type": "task_error", "message": ...}`` (plain words).
"""

from __future__ import annotations

import threading
from typing import Any

from sati.tasks.goal_spec import goal_from_spec
from sati.tasks.runner import RUNNING, TaskRunner, next_revision
from sati.tasks.suggest import suggest

#: The commands the panel understands (the GUI's message schema reads this list).
COMMANDS = ("suggest", "goal", "confirm_step", "confirm_all", "stop", "undo", "cancel")


class TaskPanel:
    """One goal at a time for one session."""

    def __init__(self, session: Any) -> None:
        self.session = session
        self.runner: TaskRunner | None = None
        self._lock = threading.Lock()

    def handle(self, command: str, goal: Any = None) -> dict[str, Any]:
        """Carries out one command; never raises for bad input (the reply says what is wrong)."""
        if command not in COMMANDS:
            return _error(f"unknown task command {str(command)[:40]!r}; one of {', '.join(COMMANDS)}")
        try:
            return getattr(self, f"_{command}")(goal)
        except (ValueError, RuntimeError, KeyError) as e:
            return _error(str(e.args[0]) if e.args else str(e))

    def _suggest(self, _: Any) -> dict[str, Any]:
        if self.runner is not None and self.runner.status == RUNNING:
            # nothing can be done by hand while the sequence runs; answering at once keeps the
            # GUI's workers free for Stop and Undo (the GUI asks again when the sequence ends)
            return {"type": "suggestions", "items": []}
        goal = self.runner.goal if self.runner is not None and self.runner.status != "done" else None
        return {"type": "suggestions", "items": [s.as_dict() for s in suggest(self.session, goal=goal, k=5)]}

    def _goal(self, spec: Any) -> dict[str, Any]:
        goal = goal_from_spec(spec)
        with self._lock:
            if self.runner is not None and self.runner.status == RUNNING:
                raise RuntimeError("a sequence is running; stop it before stating a new goal")
            self.runner = TaskRunner(self.session, goal)
        return self.view()

    def _confirm_step(self, _: Any) -> dict[str, Any]:
        self._current().confirm(all_steps=False)
        return self.view()

    def _confirm_all(self, _: Any) -> dict[str, Any]:
        self._current().confirm(all_steps=True)
        return self.view()

    def _stop(self, _: Any) -> dict[str, Any]:
        self._current().stop()
        return self.view()

    def _undo(self, _: Any) -> dict[str, Any]:
        self._current().undo()
        return self.view()

    def _cancel(self, _: Any) -> dict[str, Any]:
        runner = self.runner
        if runner is not None and runner.status == RUNNING:
            runner.stop()
        self.runner = None
        return {"type": "task", "status": "none", "plan": {"steps": [], "feasible": True, "reason": ""},
                "executed": [], "ghosts": [], "revision": next_revision()}

    def _current(self) -> TaskRunner:
        if self.runner is None:
            raise RuntimeError("no goal has been stated")
        return self.runner

    def view(self) -> dict[str, Any]:
        """The task as the panel shows it (with the ghosts of the intermediate states)."""
        return {"type": "task", **self._current().as_dict()}


def _error(message: str) -> dict[str, Any]:
    return {"type": "task_error", "message": message}
