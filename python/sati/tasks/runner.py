"""The supervised sequence runner: a goal's plan runs only as the operator confirms it.

The operator states a goal (one interaction) and reviews the proposed plan; each confirmation
(one interaction) runs either the next step or the whole sequence. Every step is an ordinary
engine action, verified against what is perceived after it. Before each step the scene is
perceived again; when it changed, or a step failed, or the operator stopped or undid, the plan
is repaired from what is seen and waits for a new confirmation. Stop and Undo work at any time.
"""

from __future__ import annotations

import itertools
import logging
import threading
from dataclasses import dataclass, field
from typing import Any

from sati.tasks.checks import Checks
from sati.tasks.goals import Goal
from sati.tasks.identity import reidentify, renamed
from sati.tasks.layout import Layout
from sati.tasks.plan import Plan, Step
from sati.tasks.planner import PlannerParams, plan
from sati.tasks.verify import VerifyParams, changes, outcome
from sati.tasks.view import perceived

_log = logging.getLogger(__name__)

#: Runner statuses: the plan waits for a confirmation, runs, is finished, or cannot be reached.
AWAITING, RUNNING, DONE, UNREACHABLE = "awaiting_confirmation", "running", "done", "unreachable"

#: One count for every task view of the process: a view with a higher revision was taken later
#: (the GUI ignores a view older than the one it shows: replies and events may cross).
_REVISIONS = itertools.count(1)
_REVISION_LOCK = threading.Lock()


def next_revision() -> int:
    """The revision number of the next task view (increasing over the whole process)."""
    with _REVISION_LOCK:
        return next(_REVISIONS)


@dataclass(frozen=True)
class Executed:
    """One executed step: what ran, on which confirmation, and whether its outcome was verified."""

    step: Step
    confirmation: int      #: the number of the confirmation that allowed it (1, 2, ...)
    ok: bool               #: the engine reported success
    verified: bool         #: the perceived outcome matched the step's expectation
    message: str = ""      #: the engine's error or the mismatch, in plain words
    arm: str | None = None
    seconds: float = 0.0


@dataclass
class RunnerReport:
    """Where the runner stands after a confirmation finished."""

    status: str
    plan: Plan
    executed: list[Executed] = field(default_factory=list)
    note: str = ""  #: why the plan was repaired or stopped, in plain words


class TaskRunner:
    """Plans a goal and executes the plan under supervision.

    Args:
        session: the engine (``sati.engine.Session``; its public API only).
        goal: what the operator asked for (sati.tasks.goals).
        checks: shared feasibility cache (a new one when None).
        planner: planner settings.
        verify: outcome tolerances.

    The constructor plans at once (stating the goal: one interaction); nothing moves until
    :meth:`confirm` (or :meth:`confirm_step` / :meth:`confirm_all`).
    """

    def __init__(self, session: Any, goal: Goal, *, checks: Checks | None = None,
                 planner: PlannerParams | None = None, verify: VerifyParams | None = None) -> None:
        self.session = session
        self.goal = goal
        self.checks = checks or Checks(session)
        self.planner = planner or PlannerParams()
        self.verify = verify or VerifyParams()
        self.interactions = 1  #: the goal itself; +1 per confirmation, stop or undo
        self.confirmations = 0
        self.executed: list[Executed] = []
        self.repairs = 0
        self.note = ""
        self._stop = threading.Event()
        self._worker: threading.Thread | None = None
        #: set by a confirmation, cleared by the worker *before* its last event, so that the
        #: last event already shows the state the operator is left in (not "running")
        self._running = False
        self._lock = threading.Lock()
        #: held while deciding to start a step and starting it, and while Stop is taken, so that
        #: a Stop either prevents the step or finds it running (and stops it)
        self._starting = threading.Lock()
        self._view = threading.Lock()
        self._seen: Layout | None = None  #: the last layout planned from (to re-find lost objects)
        self.plan = self._replan("")
        self._emit()

    # -- what the operator sees ----------------------------------------------------------------

    @property
    def status(self) -> str:
        if self._running:
            return RUNNING
        if not self.plan.feasible:
            return UNREACHABLE
        return DONE if self.plan.done else AWAITING

    def report(self) -> RunnerReport:
        return RunnerReport(self.status, self.plan, list(self.executed), self.note)

    def as_dict(self) -> dict[str, Any]:
        """The state for the GUI: status, the proposed plan, what ran, the interactions."""
        with self._view:  # the revision and the state it numbers are taken together
            revision = next_revision()
            layout = self._seen or self.plan.start  # with the held object: every name known
            status, plan_now, executed = self.status, self.plan, list(self.executed)
        try:
            goal = self.goal.describe(layout)
        except KeyError:  # the goal names an object that is not seen
            goal = self.goal.kind.replace("_", " ")
        return {"status": status, "note": self.note, "goal": goal, "plan": plan_now.as_dict(layout),
                "executed": [{"text": e.step.describe(layout), "ok": e.ok, "verified": e.verified,
                              "message": e.message, "confirmation": e.confirmation} for e in executed],
                "interactions": self.interactions, "repairs": self.repairs, "ghosts": _ghosts(plan_now),
                "revision": revision}

    def ghosts(self) -> list[dict[str, Any]]:
        """Where each placing step of the shown plan leaves its object (the GUI's ghosts of the
        intermediate states): step index, object id, pose (world frame) and box size (m)."""
        return _ghosts(self.plan)

    # -- the operator's commands -----------------------------------------------------------------

    def confirm(self, *, all_steps: bool = False) -> threading.Thread:
        """Runs the next step (or the whole sequence) of the shown plan on a worker thread.

        Raises:
            RuntimeError: nothing to confirm (running, done, or unreachable).
        """
        with self._lock:
            if self.status != AWAITING:
                raise RuntimeError(f"nothing to confirm: the task is {self.status.replace('_', ' ')}")
            self.interactions += 1
            self.confirmations += 1
            self._stop.clear()
            self._running = True
            self._worker = threading.Thread(target=self._run, args=(self.confirmations, all_steps, self.plan),
                                            daemon=True, name="sati-task")
            self._worker.start()
            return self._worker

    def confirm_step(self) -> RunnerReport:
        """Confirms and runs the next step; returns when it is done."""
        self.confirm(all_steps=False).join()
        return self.report()

    def confirm_all(self) -> RunnerReport:
        """Confirms and runs the whole sequence; returns when it ends, is stopped or needs a
        new confirmation after a repair."""
        self.confirm(all_steps=True).join()
        return self.report()

    def wait(self, timeout: float | None = None) -> RunnerReport:
        """Waits for the running confirmation to end."""
        worker = self._worker
        if worker is not None:
            worker.join(timeout)
        return self.report()

    def stop(self) -> RunnerReport:
        """Stops the sequence: the running action stops (the engine reverts it) and no further
        step starts. The plan is then repaired from what is seen and waits for confirmation."""
        self.interactions += 1
        with self._starting:
            self._stop.set()
        if self._running:  # told at once: the arm may take a while to stop and return
            self.note = "stopping: the arm stops and returns"
            self._emit()
        self.session.stop()
        return self.wait()

    def undo(self) -> RunnerReport:
        """Undoes the last action (during a step: stops it and reverts it), then re-plans from
        what is seen; the repaired plan waits for a confirmation."""
        self.interactions += 1
        if self.status == RUNNING:
            with self._starting:
                self._stop.set()
            self.session.undo()
            self.wait()
            why = "undone by the operator"
        else:
            result = self.session.undo()
            why = "undone by the operator" if result.ok else (result.error.message if result.error else "undo failed")
        self.plan = self._replan(why)
        self._emit()
        return self.report()

    # -- the worker ----------------------------------------------------------------------------

    def _run(self, confirmation: int, all_steps: bool, shown: Plan) -> None:
        try:
            self._steps(confirmation, all_steps, shown)
        except Exception:  # noqa: BLE001 -- a broken invariant: logged loudly; nothing more runs on a stale plan
            _log.exception("the task worker failed")
            self.plan = Plan((), False, "the task stopped on an internal error (details in the log); "
                                        "state the goal again", shown.start)
        finally:
            self._running = False
            self._emit()

    def _steps(self, confirmation: int, all_steps: bool, shown: Plan) -> None:
        """Runs the shown plan's steps until one needs a new confirmation; leaves the next plan
        (the rest of the shown one, or a repaired one) in ``self.plan``."""
        seen = shown.start
        names = shown.start if self._seen is None else self._seen  # with the held object
        for index, step in enumerate(shown.steps):
            if self._stop.is_set():
                self.plan = self._replan("stopped by the operator")
                break
            layout, held = self._look()
            if reidentify(seen, layout):
                self.plan = self._replan("perception lost some objects and found them again under new ids")
                break
            moved = changes(seen, layout, self.verify, ignore=(step.object_id,) if held else ())
            if moved:
                self.plan = self._replan(f"the scene changed ({'; '.join(moved)})")
                break
            done = self._execute(step, confirmation, names)
            if done is None:  # stopped before the step started
                self.plan = self._replan("stopped by the operator")
                break
            if not (done.ok and done.verified):
                why = "stopped by the operator" if self._stop.is_set() else f"{step.describe(names)} failed: {done.message}"
                self.plan = self._replan(why)
                break
            seen, _ = self._look(again=False)
            if not all_steps and index + 1 < len(shown.steps):
                self.plan = Plan(shown.steps[index + 1:], True, f"{len(shown.steps) - index - 1} steps", seen,
                                 shown.layouts[index + 1:])
                break
        else:
            self.plan = self._replan("")

    def _execute(self, step: Step, confirmation: int, names: Layout) -> Executed | None:
        """Runs one step and checks its outcome; None when Stop came before it started."""
        with self._starting:
            if self._stop.is_set():
                return None
            handle = self.session.start(step.action, **step.args)
        result = handle.result()
        if not result.ok:
            message = result.error.message if result.error else "failed"
            done = Executed(step, confirmation, False, False, message, result.arm)
        else:
            layout, held = self._look(again=False)
            mismatch = outcome(step, layout, held, self.verify, names)
            done = Executed(step, confirmation, True, mismatch is None, mismatch or "", result.arm,
                            float(result.timings.get("total_s", 0.0)))
        self.executed.append(done)
        self._emit()
        return done

    def _look(self, again: bool = True) -> tuple[Layout, Any]:
        """The perceived layout (perceived anew when ``again``); a perception that misses most
        of the objects seen before is taken once more before it is believed."""
        if again:
            before = len(self.session.objects())
            if len(self.session.perceive()) < before / 2:
                self.session.perceive()
        return perceived(self.session)

    def _replan(self, why: str) -> Plan:
        layout, held = perceived(self.session)
        if self._seen is not None:
            known = dict(self._seen.objects)
            if held is not None:
                known.pop(held.id, None)
            if len(layout.objects) < len(known) / 2:
                layout, held = self._look()
            mapping = reidentify(Layout(known, self._seen.table), layout)
            if mapping:
                self.goal = renamed(self.goal, mapping)
        if why:
            self.repairs += 1
        self.note = why
        before, self._seen = self._seen, layout if held is None else layout.with_object(held)
        return plan(layout, self.goal, self.checks, held=held, params=self.planner, known=before)

    def _emit(self) -> None:
        self.session.events.emit("task", **self.as_dict())


def _ghosts(shown: Plan) -> list[dict[str, Any]]:
    return [{"step": i, "object_id": s.object_id, "x": s.expect.x, "y": s.expect.y, "z": s.expect.z,
             "yaw": s.expect.yaw, "size": list(s.expect.size)}
            for i, s in enumerate(shown.steps) if s.expect is not None]
