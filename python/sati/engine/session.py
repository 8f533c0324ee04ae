"""``Session``: the supervised-autonomy engine on the simulated robot.

The operator (GUI or script) names an object and an action; the session perceives, plans,
executes, retries with disturbances, returns to ready, reverts on failure and reports why.
One action runs at a time, on a worker thread; Stop and Undo may interrupt it.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any, Self

import numpy as np

from sati.engine.actions.base import Action, Outcome, show
from sati.engine.actions.registry import ACTIONS, REGISTRY, actions_by_state
from sati.engine.actions.undo import Undo, UndoOutcome
from sati.engine.clutter import clutter_points
from sati.engine.context import ActionContext
from sati.engine.core_watch import CoreWatch
from sati.engine.errors import ActionFailed, Interrupted
from sati.engine.events import EventBus
from sati.engine.history import HistoryEntry, Snapshot
from sati.engine.motion import MotionPlanner
from sati.engine.params import EngineParams
from sati.engine.perception import segment_cloud
from sati.engine.plan_cache import Fingerprint, PlanKeeper, Verdict, hit_words
from sati.engine.recovery import release_unregistered, return_to_ready
from sati.engine.session_log import SessionLog
from sati.engine.types import ActionError, ActionResult, Event, PerceivedObject, State
from sati.engine.workspace import Workspace
from sati.engine.world_model import WorldModel
from sati.errors import CoreDied, CoreError

_log = logging.getLogger("sati.engine")

__all__ = ["ACTIONS", "ActionHandle", "Session"]


class ActionHandle:
    """A running action (see :meth:`Session.start`)."""

    def __init__(self, action: str) -> None:
        self.action = action
        self._done = threading.Event()
        self._result: ActionResult | None = None

    def _finish(self, result: ActionResult) -> None:
        self._result = result
        self._done.set()

    def done(self) -> bool:
        return self._done.is_set()

    def result(self, timeout: float | None = None) -> ActionResult:
        """Waits for the outcome. Raises TimeoutError when it is not there in ``timeout`` s."""
        if not self._done.wait(timeout):
            raise TimeoutError(f"{self.action} did not finish within {timeout} s")
        assert self._result is not None
        return self._result


class Session:
    """The engine with its simulation, core and world model. Use as a context manager.

    Example::

        with Session(scene="default", headless=True, seed=0) as s:
            box = next(o for o in s.objects() if o.name == "red box")
            print(s.pick(box.id), s.place(0.55, 0.1, 0.0))
    """

    def __init__(self, scene: str | Path = "default", *, headless: bool = True, seed: int = 0,
                 realtime: bool = False, core: Any = None, params: EngineParams | None = None,
                 log_path: str | Path | None = None) -> None:
        """
        Args:
            scene: a packaged scene name or a scene file (see docs/simulation.md).
            headless: no pybullet window.
            seed: seeds the object placement, the camera noise and the retry disturbances.
            realtime: pace the simulation at wall-clock speed (for a person watching); False runs
                it as fast as it goes.
            core: None starts a private sati-core; a str connects to that endpoint; anything
                else is used as the core client.
            params: engine settings (EngineParams defaults when None).
            log_path: JSONL session log of every command (``sati replay`` reads it).
        """
        from sati.core import Core, CoreProcess
        from sati.sim import SimParams, Simulation
        from sati.sim.hardware import SimCamera, SimRobot

        self.params = params or EngineParams()
        self.scene_name = str(scene)
        self.seed = seed
        self.sim = Simulation(scene, seed=seed, headless=headless,
                              params=SimParams(realtime=1.0 if realtime else None))
        self._owns_core = core is None or isinstance(core, str)
        try:
            self.core = CoreProcess() if core is None else Core.connect(core) if isinstance(core, str) else core
        except Exception:
            self.sim.close()
            raise
        #: The one robot description, read by pybullet and sent to the core.
        self.robot_urdf = Path(self.sim.robot.urdf)
        #: The hardware the engine acts through; ``sim`` itself is the ground truth handle
        #: (tests, the benchmark's judge and the renderer read true poses from it).
        self.robot = SimRobot(self.sim)
        self.camera = SimCamera(self.sim)
        self.ground_truth = self.sim
        self.motion = MotionPlanner(self.core, self.robot_urdf, padding=self.params.padding,
                                    clutter_voxel=self.params.clutter.voxel)
        self.events = EventBus()
        self.ws = Workspace(self.robot, self.motion, WorldModel(self.params.association), self.params,
                            self.events, self._perceive)
        self.history: list[HistoryEntry] = self.ws.history
        self._core_watch = CoreWatch(self.core)
        #: Verdicts with their plans (``check_plan``), served on Confirm (``start(plan=...)``).
        self.plans = PlanKeeper(self.motion)
        self.log = SessionLog(log_path, {"scene": self.scene_name, "seed": seed})
        self._state = State.READY
        self._stop = threading.Event()
        self._undo_requested = False
        self._current: ActionHandle | None = None
        self._current_action: str | None = None
        self._lock = threading.RLock()
        self._rng = np.random.default_rng(seed)
        self._cloud: tuple[np.ndarray, np.ndarray] | None = None
        self._closed = False
        self.motion.ensure_robot()
        self.perceive()

    # -- lifecycle -----------------------------------------------------------------------------

    def close(self) -> None:
        """Stops any action, the core (if this session started it) and the simulation."""
        if self._closed:
            return
        self._closed = True
        self._stop.set()
        if self._current is not None and not self._current.done():
            self._current.result(timeout=30.0)
        if self._owns_core:
            self.core.close()
        self.sim.close()
        self.log.close()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- reading -------------------------------------------------------------------------------

    @property
    def state(self) -> State:
        return self._state

    @property
    def world(self) -> WorldModel:
        """The perceived table and objects."""
        return self.ws.world

    @property
    def held(self) -> PerceivedObject | None:
        return self.world.held

    def objects(self) -> list[PerceivedObject]:
        """The perceived objects on the table (world frame), with stable ids and names."""
        return self.world.objects()

    def object(self, object_id: str) -> PerceivedObject:
        """One perceived object by id. Raises KeyError with the known ids."""
        return self.world.get(object_id)

    def table(self) -> dict[str, Any] | None:
        """The perceived table: hull polygon, normal, centroid (world frame), or None."""
        t = self.world.table
        return None if t is None else {"hull": [list(p) for p in t.hull], "normal": list(t.normal),
                                       "centroid": list(t.centroid), "coefficients": list(t.coefficients)}

    def cloud(self) -> tuple[np.ndarray, np.ndarray]:
        """The last perceived cloud: (N, 3) float32 world points and (N, 3) uint8 colours."""
        if self._cloud is None:
            return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.uint8)
        return self._cloud

    def joint_state(self) -> dict[str, float]:
        """Measured robot joint positions by name (thread-safe)."""
        return self.robot.joint_state()

    def subscribe(self, callback: Callable[[Event], None]) -> Callable[[], None]:
        """Calls ``callback(event)`` for every engine event; returns an unsubscribe function."""
        return self.events.subscribe(callback)

    # -- perception ----------------------------------------------------------------------------

    def perceive(self) -> list[PerceivedObject]:
        """Captures the head camera, segments it in the core and updates the world model."""
        with self._lock:
            return self._perceive()

    def _perceive(self) -> list[PerceivedObject]:
        cloud = self.camera.capture()
        try:
            result, rounds, world_points = segment_cloud(self.core, cloud)
        except CoreDied:
            result, rounds, world_points = segment_cloud(self.core, cloud)  # on the restarted core
        objects = self.world.update(result, rounds)
        valid = np.isfinite(world_points[..., 2])
        self._cloud = (world_points[valid].astype(np.float32), cloud.rgb[valid])
        self._update_clutter()
        self.events.emit("objects", objects=[asdict(o) for o in objects])
        return objects

    def _update_clutter(self) -> None:
        """Sends the point-cloud obstacle: what is on the table but in no object (engine/clutter.py)."""
        assert self._cloud is not None
        state = self.robot.joint_state()
        seen = list(self.world.objects())
        holding = self.motion.holding()
        hand = () if holding is None else (f"{holding[0]}_hand",)
        robot, poses = self.motion.link_segments(state, also=hand)  # one request for both
        if holding is not None:  # the held object where the hand has it now
            _, obj, t_hand_obj = holding
            at = poses[hand[0]] * t_hand_obj
            seen.append(replace(obj, position=at.position, orientation=at.orientation))
        self.motion.set_clutter(clutter_points(self._cloud[0], self.world.table, seen, robot, self.params.clutter))

    # -- actions: blocking -----------------------------------------------------------------------

    def pick(self, object_id: str) -> ActionResult:
        """Picks an object up (state ready → tooled)."""
        return self.start("pick", id=object_id).result()

    def push(self, object_id: str, x: float, y: float, yaw: float | None = None) -> ActionResult:
        """Pushes an object so that its centre ends at (x, y) (state ready)."""
        return self.start("push", id=object_id, x=x, y=y, yaw=yaw).result()

    def place(self, x: float, y: float, yaw: float = 0.0) -> ActionResult:
        """Places the held object on the table at (x, y) with yaw (tooled → ready)."""
        return self.start("place", x=x, y=y, yaw=yaw).result()

    def stack(self, on_id: str, orientation: int = 0) -> ActionResult:
        """Puts the held object on another, aligned (0) or turned 90° (1) (tooled → ready)."""
        return self.start("stack", on_id=on_id, orientation=orientation).result()

    def use_as_tool(self, target_id: str, x: float, y: float) -> ActionResult:
        """Pushes another object towards (x, y) with the held object (state tooled)."""
        return self.start("use_as_tool", target_id=target_id, x=x, y=y).result()

    def undo(self) -> ActionResult:
        """Reverses the last action; during an action, stops it and reverts it."""
        return self.start("undo").result()

    def stop(self) -> ActionResult | None:
        """Stops the running action (the robot returns to ready and the state reverts)."""
        handle = self._current
        if handle is None or handle.done():
            return None
        self.log.write("command", action="stop", args={})
        self._stop.set()
        self.robot.interrupt()
        return handle.result()

    def reset_scene(self) -> None:
        """Puts the simulation back to the scene's start and forgets the history."""
        with self._lock:
            if self._state == State.EXECUTING:
                raise RuntimeError("cannot reset the scene while an action runs; stop it first")
            self.sim.reset()
            for side in ("left", "right"):
                self.motion.detach(side)
            self.ws.world = WorldModel(self.params.association)
            self.history.clear()
            self.log.write("reset", scene=self.scene_name)
            self._set_state(State.READY)
            self.events.log("info", "scene reset")
            self._perceive()

    # -- actions: non-blocking -----------------------------------------------------------------

    def start(self, action: str, *, plan: str | None = None, **args: Any) -> ActionHandle:
        """Starts an action on the worker thread and returns at once.

        The arguments are parsed and checked first, without motion or perception: an unknown
        id, a wrong state, the held object as its own target, a number that is not finite, a
        string or a bool where a number or an orientation is expected, or a target off the
        table finishes the handle at once with the refusal's code.

        Raises:
            ValueError: unknown action name.
        """
        if action not in REGISTRY:
            raise ValueError(f"unknown action {action!r}; one of {', '.join(ACTIONS)}")
        if action == "undo":
            running = self._interrupt_for_undo()
            if running is not None:
                return running
        handle = ActionHandle(action)
        with self._lock:
            try:
                typed = self._admit(REGISTRY[action], args)
                self._take_plan(action, args, plan)
            except ActionFailed as e:
                handle._finish(self._refused(action, args, self._with_collisions(ActionError(e.code, e.message))))
                return handle
            self._current, self._current_action = handle, action
            self._stop.clear()
            self._undo_requested = False
            before = self._snapshot()
            self._set_state(State.EXECUTING)
        self.log.write("command", action=action, args=args)
        threading.Thread(target=self._run, args=(handle, REGISTRY[action], typed, args, before), daemon=True,
                         name=f"sati-{action}").start()
        return handle

    def _admit(self, action: Action, args: dict[str, Any]) -> Any:
        """The boundary: the typed arguments, or ActionFailed with the refusal's exact code."""
        self._admit_state(action)
        typed = action.parse(args)
        if isinstance(action, Undo):
            action.check(self.ws, typed, self._state)
        else:
            action.check(self.ws, typed)
        return typed

    def _admit_state(self, action: Action) -> None:
        """Refuses (busy, closed, invalid_state) when the action may not start now."""
        if self._closed:
            raise ActionFailed("closed", "the session is closed")
        if self._state == State.EXECUTING or (self._current is not None and not self._current.done()):
            raise ActionFailed("busy", f"{(self._current_action or 'an action').replace('_', ' ')} is still "
                                       "running; stop it or wait")
        if self._state not in action.states:
            allowed = ", ".join(n.replace("_", " ") for n in actions_by_state()[self._state])
            raise ActionFailed("invalid_state", f"cannot {action.name.replace('_', ' ')} while "
                                                f"{self._state.value}; possible now: {allowed}")

    def _interrupt_for_undo(self) -> ActionHandle | None:
        """Undo during an action (the paper's mid-execution undo): stops the motion; the running
        action then reverts itself. Returns its handle, or None when no action runs."""
        handle = self._current
        if handle is None or handle.done() or self._state != State.EXECUTING:
            return None
        self.log.write("command", action="undo", args={"during": self._current_action})
        self.events.log("info", f"undo requested during the {(self._current_action or '').replace('_', ' ')}")
        self._undo_requested = True
        self._stop.set()
        self.robot.interrupt()
        return handle

    def _refused(self, action: str, args: dict[str, Any], error: ActionError) -> ActionResult:
        result = ActionResult(action=action, ok=False, error=error, args=args)
        self.log.write("refused", action=action, args=args, error=asdict(error))
        self.events.emit("error", action=action, code=error.code, message=error.message)
        self.events.log("warning", f"{action.replace('_', ' ')} refused: {error.message}")
        return result

    def _context(self) -> ActionContext:
        return ActionContext(robot=self.robot, camera=self.camera, motion=self.motion, world=self.world, params=self.params,
                             stop=self._stop, core_alive=self._core_watch.alive, report=self._progress,
                             log=self.events.log, rng=self._rng)

    def _progress(self, phase: str, fraction: float) -> None:
        self.events.emit("progress", action=self._current_action, phase=phase, fraction=float(fraction))

    def _set_state(self, state: State) -> None:
        previous, self._state = self._state, state
        if previous != state:
            self.events.emit("state", state=state.value, previous=previous.value)

    def _snapshot(self, state: State | None = None) -> Snapshot:
        """The resting state (the current one unless given), the objects and the held object."""
        return Snapshot(state or self._state, tuple(self.world.objects()), self.world.held)

    # -- the worker ----------------------------------------------------------------------------

    def _run(self, handle: ActionHandle, action: Action, typed: Any, args: dict[str, Any], before: Snapshot) -> None:
        try:
            self._run_action(handle, action, typed, args, before)
        finally:
            self.plans.stop_serving()
            self.plans.forget()  # the world changed: every earlier verdict is stale
            if not handle.done():  # a bug in the recovery itself: never leave the engine wedged
                _log.error("%s ended without a result; the engine returns to a resting state", action.name)
                with self._lock:
                    self._current = None
                    self._current_action = None
                    self._stop.clear()
                    self._undo_requested = False
                    self._set_state(State.TOOLED if self.motion.holding() is not None else State.READY)
                error = ActionError("internal", f"{action.label.lower()} ended unexpectedly")
                self.events.emit("error", action=action.name, code=error.code, message=error.message)
                handle._finish(ActionResult(action=action.name, ok=False, error=error, args=args))

    def _perform(self, ctx: ActionContext, action: Action, typed: Any, before: Snapshot) -> tuple[Outcome, str | None]:
        """Performs, re-perceives and verifies. Returns (outcome, the mismatch message or None)."""
        outcome = action.perform(self.ws, ctx, typed, before)
        with self._lock:
            self._set_state(outcome.state)
        self.ws.perceive(ctx)
        try:
            action.verify(self.ws, outcome)
        except ActionFailed as e:
            return outcome, e.message
        return outcome, None

    def _entry(self, action: Action, args: dict[str, Any], before: Snapshot, outcome: Outcome,
               result: ActionResult) -> HistoryEntry:
        subject = outcome.subject
        if isinstance(outcome, UndoOutcome) and outcome.undoes is not None and outcome.by is not None:
            args = {"of": outcome.undoes.action, "by": outcome.by[0], **outcome.by[1]}
        return HistoryEntry(action=action.name, args=args, result=result, before=before,
                            after=self._snapshot(outcome.state), subject=subject.id if subject else None,
                            subject_before=subject, t_hand_obj=outcome.t_hand_obj, undoable=action.reversible)

    def _run_action(self, handle: ActionHandle, action: Action, typed: Any, args: dict[str, Any],
                    before: Snapshot) -> None:
        started = time.monotonic()
        name, words = action.name, action.label.lower()
        ctx = self._context()
        self.events.emit("action_started", action=name, args=args)
        outcome: Outcome | None = None
        error: ActionError | None = None
        try:
            if self._core_watch.ensure(self.motion):
                self.events.log("warning", "the core had stopped while the robot was idle; it was restarted")
            outcome, mismatch = self._perform(ctx, action, typed, before)
            if mismatch is not None:
                error = ActionError("outcome_mismatch", mismatch)
                self._recover(ctx, before)
        except Interrupted:
            if self._undo_requested:
                error = self._revert_interrupted(ctx, action, typed, before)
            else:
                error = ActionError("interrupted", f"the {words} was stopped by the operator")
                self._recover(ctx, before)
        except ActionFailed as e:
            error = ActionError(e.code, e.message)
            self._recover(ctx, before)
        except CoreDied as e:
            _log.debug("core died: %s", e.message)
            error = ActionError("core_died", f"the planning service stopped during the {words}; it was "
                                             "restarted and the robot returned to ready")
            self._recover(ctx, before)
        except CoreError as e:
            _log.debug("core error %s: %s", e.code, e.message)
            error = ActionError(e.code, f"the {words} failed: the planning service could not answer a request")
            self._recover(ctx, before)
        except Exception as e:  # noqa: BLE001 -- a bug must not leave the engine wedged in "executing"
            _log.exception("%s failed unexpectedly", name)
            error = ActionError("internal", f"the {words} failed unexpectedly: {e}")
            self._recover(ctx, before)
        error = self._with_collisions(error)
        timings = {**ctx.timings.as_dict(), "total_s": time.monotonic() - started}
        arm = outcome.arm if outcome is not None else None
        result = ActionResult(action=name, ok=error is None, error=error, arm=arm, attempts=ctx.attempts,
                              timings=timings, args=args)
        if outcome is not None and (error is None or error.code == "outcome_mismatch"):
            self.history.append(self._entry(action, args, before, outcome, result))
            if error is None and isinstance(outcome, UndoOutcome) and outcome.undoes is not None:
                outcome.undoes.undone = True
            if error is None and self._undo_requested and name != "undo":
                error = self._undo_completed(ctx, name)  # undo came as the action was finishing
                result = ActionResult(action=name, ok=False, error=error, arm=arm, attempts=ctx.attempts,
                                      timings=timings, args=args)
        if error is not None and error.code == "undone":
            self.events.log("info", error.message)  # what the operator asked for: not an error window
        elif error is not None:
            self.events.emit("error", action=name, code=error.code, message=error.message)
            self.events.log("error", f"the {words} failed: {error.message}")
        self.log.write("outcome", action=name, ok=result.ok, error=asdict(error) if error else None,
                       arm=result.arm, timings=timings)
        with self._lock:
            self._current = None
            self._current_action = None
            self._stop.clear()
            self._undo_requested = False
        self.events.emit("action_finished", action=name, ok=result.ok, result=asdict(result))
        handle._finish(result)

    def _undo_completed(self, ctx: ActionContext, name: str) -> ActionError:
        """Undo that arrived while the action was completing: the action is undone as a whole."""
        self._stop.clear()
        undo = REGISTRY["undo"]
        words = name.replace("_", " ")
        try:
            before = self._snapshot()
            outcome, mismatch = self._perform(ctx, undo, undo.parse({}), before)
            result = ActionResult(action="undo", ok=mismatch is None,
                                  error=None if mismatch is None else ActionError("outcome_mismatch", mismatch))
            self.history.append(self._entry(undo, {}, before, outcome, result))
            if mismatch is not None:
                self._recover(ctx, self._snapshot())
                return ActionError("undo_failed", f"could not undo the {words}: {mismatch}")
            if isinstance(outcome, UndoOutcome) and outcome.undoes is not None:
                outcome.undoes.undone = True
        except (ActionFailed, CoreError, Interrupted) as e:
            self._recover(ctx, self._snapshot())
            return ActionError("undo_failed", f"could not undo the {words}: {getattr(e, 'message', str(e))}")
        return ActionError("undone", f"the {words} was completed and then undone")

    def _revert_interrupted(self, ctx: ActionContext, action: Action, typed: Any,
                            before: Snapshot) -> ActionError | None:
        """Undo during an action: stop it, then put things back as they were before it."""
        self._stop.clear()
        ctx.stop.clear()
        words = action.label.lower()
        try:
            release_unregistered(self.ws)
            return_to_ready(self.ws, ctx)
            self.ws.perceive(ctx)
            action.revert(self.ws, ctx, typed, before)
            with self._lock:
                self._set_state(State.TOOLED if self.motion.holding() is not None else State.READY)
            self.ws.perceive(ctx)
        except (ActionFailed, CoreError, Interrupted) as e:
            message = getattr(e, "message", str(e)) or "interrupted"
            self._recover(ctx, before)
            return ActionError("undo_failed", f"could not revert the interrupted {words}: {message}")
        self.events.log("info", f"the {words} was interrupted and reverted")
        return ActionError("undone", f"the {words} was stopped and reverted by undo")

    def _recover(self, ctx: ActionContext, before: Snapshot) -> None:
        """After a failure: back to ready, the previous state (as far as the hands allow), and a
        fresh perception of the world."""
        self._stop.clear()
        ctx.stop.clear()
        release_unregistered(self.ws)
        for _ in range(2):
            try:
                return_to_ready(self.ws, ctx)
                break
            except CoreDied:
                continue  # the core was restarted: try once more on the new one
            except Exception as e:  # noqa: BLE001 -- the robot stays where it is; the state stays consistent
                self.events.log("error", f"the robot could not return to ready: {getattr(e, 'message', e)}")
                break
        hand = self.motion.holding()
        if hand is not None and not self.ws.gripper_holds(hand[0]):
            self.events.log("warning", f"{hand[1].name} is no longer in the hand")
            self.motion.detach(hand[0])
            self.world.set_held(None)
            hand = None
        with self._lock:
            self._set_state(State.TOOLED if hand is not None else State.READY)
        try:
            self._perceive()
        except Exception as e:  # noqa: BLE001 -- perception after a failure is best effort
            self.events.log("warning", f"re-perception after the failure did not work: {e}")

    # -- feasibility and preview ---------------------------------------------------------------

    def feasibility(self, action: str, **args: Any) -> tuple[bool, str]:
        """Whether an action can be done now, and why not. Plans without moving the robot.
        Holds the session lock, so no action starts while the planning scene is borrowed.
        A push or use as a tool without x and y (a menu entry) checks only the object."""
        if action not in REGISTRY:
            return False, f"unknown action {show(action)}"
        act = REGISTRY[action]
        with self._lock:
            try:
                if self._is_menu_question(act, args):
                    self._admit_state(act)
                    act.check_subject(self.ws, args[act.needs_object])  # type: ignore[index]
                    return True, ""
                typed = self._admit(act, args)
                return act.feasibility(self.ws, self._context(), typed)
            except ActionFailed as e:
                return False, e.message
            except CoreError as e:
                _log.debug("feasibility of %s: core error %s: %s", action, e.code, e.message)
                return False, "the planning service could not answer; try again"

    # -- kept plans: the verdict the action runs ----------------------------------------------

    def check_plan(self, action: str, **args: Any) -> Verdict:
        """Like :meth:`feasibility`, and the action's first motion is planned as the action would
        plan it; the verdict and that plan are kept under ``Verdict.plan_id`` for
        ``start(action, plan=plan_id, **args)``. An infeasible verdict names the colliding robot
        part and obstacle in ``collisions`` when the planner can tell."""
        with self._lock:
            self.plans.clear_collisions()
            with self.plans.recording() as rec:
                ok, reason = self.feasibility(action, **args)
                if ok and action in REGISTRY and not self._is_menu_question(REGISTRY[action], args):
                    ok, reason = self._plan_first_motion(action, args, reason)
            collisions = () if ok else self.plans.blocking_pairs(rec)
            hit = hit_words(collisions, self._object_name)
            if hit and hit not in reason:
                reason = f"{reason} ({hit})"
            kept = self.plans.keep(action, args, ok, reason, self._fingerprint(), rec, collisions)
            return Verdict(ok, reason, kept.id, collisions)

    def _plan_first_motion(self, action: str, args: dict[str, Any], note: str) -> tuple[bool, str]:
        """(True, note) when the action's first motion can be planned now, else (False, why)."""
        try:
            typed = self._admit(REGISTRY[action], args)
            REGISTRY[action].preview(self.ws, self._context(), typed)
        except ActionFailed as e:
            return False, e.message
        except CoreError as e:
            _log.debug("planning %s: core error %s: %s", action, e.code, e.message)
            return False, "the planning service could not answer; try again"
        return True, note

    def _take_plan(self, action: str, args: dict[str, Any], plan_id: str | None) -> None:
        """Serves the confirmed verdict's plan when nothing changed since; else plans again.

        Raises:
            ActionFailed: ("infeasible") the verdict, or the fresh one, says it cannot be done.
        """
        self.plans.stop_serving()
        self.plans.clear_collisions()
        if plan_id is None:
            return
        kept = self.plans.get(str(plan_id))
        if kept is None:
            changed: str | None = "the check is no longer current"
        elif (kept.action, kept.args) != (action, args):
            changed = "the target is not the one checked"
        else:
            changed = kept.fingerprint.differs(self._fingerprint())
        if changed is not None:
            _log.debug("plan %s of %s is stale (%s); planning again", plan_id, action, changed)
            kept = self.plans.get(self.check_plan(action, **args).plan_id or "")
        if kept is None or not kept.ok:
            reason = kept.reason if kept is not None else "it could not be checked"
            self.plans.note_collisions(kept.collisions if kept is not None else ())
            raise ActionFailed("infeasible", f"cannot {action.replace('_', ' ')}: {reason}")
        self.plans.serve(kept)

    def _object_name(self, object_id: str) -> str | None:
        try:
            return self.world.get(object_id).name
        except KeyError:
            return None

    def _fingerprint(self) -> Fingerprint:
        """What a verdict depends on: state, held object, object poses, joints."""
        held = self.world.held
        objects = {o.id: (*map(float, o.position), float(o.yaw)) for o in self.world.objects()}
        return Fingerprint(self._state.value, held.id if held is not None else None, objects,
                           {k: float(v) for k, v in self.robot.joint_state().items()})

    def _with_collisions(self, error: ActionError | None) -> ActionError | None:
        """The error with the collision pairs the planner reported for it (if any)."""
        pairs = self.plans.collisions()
        if error is None or error.collisions or not pairs:
            return error
        return ActionError(error.code, error.message, pairs)

    @staticmethod
    def _is_menu_question(action: Action, args: dict[str, Any]) -> bool:
        """A menu entry names only the object; the target (x, y) is chosen afterwards."""
        missing = [f for f in action.fields if f.required and f.name not in args]
        return (bool(missing) and action.needs_object is not None and action.needs_object in args
                and all(f.kind == "number" for f in missing))

    def suggest(self, goal: Any = None, k: int = 5) -> list[Any]:
        """Up to ``k`` ranked suggestions of the next action (see sati.tasks.suggest)."""
        from sati.tasks import suggest

        return suggest(self, goal=goal, k=k)

    def preview(self, action: str, **args: Any) -> list[Any]:
        """The first planned motion of an action (for the GUI's ghost arm), without executing it.

        Raises:
            ActionFailed: the action is not feasible now (the message says why).
        """
        if action not in REGISTRY:
            raise ActionFailed("invalid_argument", f"unknown action {show(action)}")
        with self._lock:
            typed = self._admit(REGISTRY[action], args)
            ok, reason = REGISTRY[action].feasibility(self.ws, self._context(), typed)
            if not ok:
                raise ActionFailed("infeasible", reason)
            return REGISTRY[action].preview(self.ws, self._context(), typed)
