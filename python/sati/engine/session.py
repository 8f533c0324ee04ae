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
from dataclasses import asdict
from pathlib import Path
from typing import Any, Self

import numpy as np

from sati.engine import dispatch
from sati.engine.context import ActionContext
from sati.engine.errors import ActionFailed, Interrupted
from sati.engine.events import EventBus
from sati.engine.history import HistoryEntry, Snapshot
from sati.engine.motion import MotionPlanner
from sati.engine.params import EngineParams
from sati.engine.perception import segment_cloud
from sati.engine.session_log import SessionLog
from sati.engine.types import (
    ACTIONS_BY_STATE,
    ActionError,
    ActionResult,
    Event,
    PerceivedObject,
    State,
)
from sati.engine.world_model import WorldModel
from sati.errors import CoreDied, CoreError

_log = logging.getLogger("sati.engine")

ACTIONS = ("pick", "push", "place", "stack", "use_as_tool", "undo")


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
        self.world = WorldModel(self.params.association)
        self.motion = MotionPlanner(self.core, self.robot_urdf, padding=self.params.padding)
        self.events = EventBus()
        self.history: list[HistoryEntry] = []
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
        return self.sim.joint_state()

    def subscribe(self, callback: Callable[[Event], None]) -> Callable[[], None]:
        """Calls ``callback(event)`` for every engine event; returns an unsubscribe function."""
        return self.events.subscribe(callback)

    # -- perception ----------------------------------------------------------------------------

    def perceive(self) -> list[PerceivedObject]:
        """Captures the head camera, segments it in the core and updates the world model."""
        with self._lock:
            return self._perceive()

    def _perceive(self) -> list[PerceivedObject]:
        cloud = self.sim.capture()
        try:
            result, rounds, world_points = segment_cloud(self.core, cloud)
        except CoreDied:
            result, rounds, world_points = segment_cloud(self.core, cloud)  # on the restarted core
        objects = self.world.update(result, rounds)
        valid = np.isfinite(world_points[..., 2])
        self._cloud = (world_points[valid].astype(np.float32), cloud.rgb[valid])
        self.events.emit("objects", objects=[asdict(o) for o in objects])
        return objects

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
        self.sim.interrupt()
        return handle.result()

    def reset_scene(self) -> None:
        """Puts the simulation back to the scene's start and forgets the history."""
        with self._lock:
            if self._state == State.EXECUTING:
                raise RuntimeError("cannot reset the scene while an action runs; stop it first")
            self.sim.reset()
            for side in ("left", "right"):
                self.motion.detach(side)
            self.world = WorldModel(self.params.association)
            self.history.clear()
            self._set_state(State.READY)
            self.events.log("info", "scene reset")
            self._perceive()

    # -- actions: non-blocking -----------------------------------------------------------------

    def start(self, action: str, **args: Any) -> ActionHandle:
        """Starts an action on the worker thread and returns at once.

        Raises:
            ValueError: unknown action name.
        """
        if action not in ACTIONS:
            raise ValueError(f"unknown action {action!r}; one of {', '.join(ACTIONS)}")
        if action == "undo":
            running = self._interrupt_for_undo()
            if running is not None:
                return running
        handle = ActionHandle(action)
        with self._lock:
            refusal = self._refusal(action)
            if refusal is not None:
                handle._finish(self._refused(action, args, refusal))
                return handle
            self._current, self._current_action = handle, action
            self._stop.clear()
            self._undo_requested = False
            before = self._snapshot()
            self._set_state(State.EXECUTING)
        self.log.write("command", action=action, args=args)
        threading.Thread(target=self._run, args=(handle, action, args, before), daemon=True,
                         name=f"sati-{action}").start()
        return handle

    def _interrupt_for_undo(self) -> ActionHandle | None:
        """Undo during an action (the paper's mid-execution undo): stops the motion; the running
        action then reverts itself. Returns its handle, or None when no action runs."""
        handle = self._current
        if handle is None or handle.done() or self._state != State.EXECUTING:
            return None
        self.log.write("command", action="undo", args={"during": self._current_action})
        self.events.log("info", f"undo requested during {self._current_action}")
        self._undo_requested = True
        self._stop.set()
        self.sim.interrupt()
        return handle

    def _refusal(self, action: str) -> ActionError | None:
        if self._closed:
            return ActionError("closed", "the session is closed")
        if self._state == State.EXECUTING or (self._current is not None and not self._current.done()):
            return ActionError("busy", f"{self._current_action or 'an action'} is still running; stop it or wait")
        if action != "undo" and action not in ACTIONS_BY_STATE[self._state]:
            allowed = ", ".join(ACTIONS_BY_STATE[self._state])
            return ActionError("invalid_state", f"cannot {action.replace('_', ' ')} while {self._state.value}; "
                                                f"possible now: {allowed}")
        return None

    def _refused(self, action: str, args: dict[str, Any], error: ActionError) -> ActionResult:
        result = ActionResult(action=action, ok=False, error=error, args=args)
        self.events.emit("error", action=action, code=error.code, message=error.message)
        self.events.log("warning", f"{action} refused: {error.message}")
        return result

    def _context(self) -> ActionContext:
        return ActionContext(sim=self.sim, motion=self.motion, world=self.world, params=self.params,
                             stop=self._stop, core_alive=self._core_alive, report=self._progress,
                             log=self.events.log, rng=self._rng)

    def _core_alive(self) -> bool:
        """False once a core this session owns has exited (checked at every simulation step)."""
        if not hasattr(self.core, "_process"):
            return True  # a remote core: its death shows at the next request
        process = self.core._process
        return process is not None and process.poll() is None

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

    def _run(self, handle: ActionHandle, action: str, args: dict[str, Any], before: Snapshot) -> None:
        try:
            self._run_action(handle, action, args, before)
        finally:
            if not handle.done():  # a bug in the recovery itself: never leave the engine wedged
                _log.error("%s ended without a result; the engine returns to a resting state", action)
                with self._lock:
                    self._current = None
                    self._current_action = None
                    self._stop.clear()
                    self._undo_requested = False
                    self._set_state(State.TOOLED if self.motion.holding() is not None else State.READY)
                error = ActionError("internal", f"{action.replace('_', ' ')} ended unexpectedly")
                self.events.emit("error", action=action, code=error.code, message=error.message)
                handle._finish(ActionResult(action=action, ok=False, error=error, args=args))

    def _run_action(self, handle: ActionHandle, action: str, args: dict[str, Any], before: Snapshot) -> None:
        started = time.monotonic()
        ctx = self._context()
        self.events.emit("action_started", action=action, args=args)
        entry: HistoryEntry | None = None
        error: ActionError | None = None
        arm = None
        try:
            entry = dispatch.perform(self, ctx, action, args, before)
            arm = entry.result.arm if entry else None
        except Interrupted:
            if self._undo_requested:
                error = self._revert_interrupted(ctx, action, args, before)
            else:
                error = ActionError("interrupted", f"{action.replace('_', ' ')} was stopped by the operator")
                self._recover(ctx, before)
        except ActionFailed as e:
            error = ActionError(e.code, e.message)
            self._recover(ctx, before)
        except CoreDied as e:
            error = ActionError("core_died", f"the core stopped during {action.replace('_', ' ')} ({e.message})")
            self._recover(ctx, before)
        except CoreError as e:
            error = ActionError(e.code, f"{action.replace('_', ' ')} failed in the core: {e.message}")
            self._recover(ctx, before)
        except Exception as e:  # noqa: BLE001 -- a bug must not leave the engine wedged in "executing"
            _log.exception("%s failed unexpectedly", action)
            error = ActionError("internal", f"{action.replace('_', ' ')} failed unexpectedly: {e}")
            self._recover(ctx, before)
        total = time.monotonic() - started
        timings = {**ctx.timings.as_dict(), "total_s": total}
        if error is None and entry is not None:
            entry.result = ActionResult(action=action, ok=True, arm=arm, attempts=ctx.attempts, timings=timings,
                                        args=args)
            entry.after = self._snapshot(entry.after.state)
            self.history.append(entry)
            if self._undo_requested and action != "undo":
                error = self._undo_completed(ctx, action)  # undo came as the action was finishing
        result = entry.result if error is None and entry is not None else ActionResult(
            action=action, ok=False, error=error, arm=arm, attempts=ctx.attempts, timings=timings, args=args)
        if error is not None and error.code == "undone":
            self.events.log("info", error.message)  # what the operator asked for: not an error window
        elif error is not None:
            self.events.emit("error", action=action, code=error.code, message=error.message)
            self.events.log("error", f"{action.replace('_', ' ')} failed: {error.message}")
        self.log.write("outcome", action=action, ok=result.ok, error=asdict(error) if error else None,
                       arm=result.arm, timings=timings)
        with self._lock:
            self._current = None
            self._current_action = None
            self._stop.clear()
            self._undo_requested = False
        self.events.emit("action_finished", action=action, ok=result.ok, result=asdict(result))
        handle._finish(result)

    def _undo_completed(self, ctx: ActionContext, action: str) -> ActionError:
        """Undo that arrived while the action was completing: the action is undone as a whole."""
        self._stop.clear()
        try:
            entry = dispatch.perform(self, ctx, "undo", {}, self._snapshot())
            self.history.append(entry)
        except (ActionFailed, CoreError, Interrupted) as e:
            self._recover(ctx, self._snapshot())
            return ActionError("undo_failed", f"could not undo the {action.replace('_', ' ')}: "
                                              f"{getattr(e, 'message', str(e))}")
        return ActionError("undone", f"{action.replace('_', ' ')} was completed and then undone")

    def _revert_interrupted(self, ctx: ActionContext, action: str, args: dict[str, Any],
                            before: Snapshot) -> ActionError | None:
        """Undo during an action: stop it, then put things back as they were before it."""
        self._stop.clear()
        ctx.stop.clear()
        try:
            dispatch.revert_interrupted(self, ctx, action, args, before)
        except (ActionFailed, CoreError, Interrupted) as e:
            message = getattr(e, "message", str(e)) or "interrupted"
            self._recover(ctx, before)
            return ActionError("undo_failed", f"could not revert the interrupted {action.replace('_', ' ')}: {message}")
        self.events.log("info", f"{action.replace('_', ' ')} was interrupted and reverted")
        return ActionError("undone", f"{action.replace('_', ' ')} was stopped and reverted by undo")

    def _recover(self, ctx: ActionContext, before: Snapshot) -> None:
        """After a failure: back to ready, the previous state (as far as the hands allow), and a
        fresh perception of the world."""
        self._stop.clear()
        ctx.stop.clear()
        dispatch.release_unregistered(self)
        for _ in range(2):
            try:
                dispatch.return_to_ready(self, ctx)
                break
            except CoreDied:
                continue  # the core was restarted: try once more on the new one
            except Exception as e:  # noqa: BLE001 -- the robot stays where it is; the state stays consistent
                self.events.log("error", f"the robot could not return to ready: {getattr(e, 'message', e)}")
                break
        hand = self.motion.holding()
        if hand is not None and not dispatch.gripper_holds(self, hand[0]):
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
        Holds the session lock, so no action starts while the planning scene is borrowed."""
        with self._lock:
            return dispatch.feasibility(self, action, args)

    def suggest(self, goal: Any = None, k: int = 5) -> list[Any]:
        """Up to ``k`` ranked suggestions of the next action (see sati.tasks.suggest)."""
        from sati.tasks import suggest

        return suggest(self, goal=goal, k=k)

    def preview(self, action: str, **args: Any) -> list[Any]:
        """The first planned motion of an action (for the GUI's ghost arm), without executing it.

        Raises:
            ActionFailed: the action is not feasible now (the message says why).
        """
        with self._lock:
            return dispatch.preview(self, action, args)
