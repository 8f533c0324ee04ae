"""Between the engine's Session and the browsers: scene drawing, events, queries, actions.

The bridge lives on the server's asyncio loop. Blocking Session calls (feasibility, preview,
perceive, reset, waiting for an action) run in worker threads; engine events arrive on the
engine's thread and are handed to the loop with ``call_soon_threadsafe``. What the browsers
must see goes out through the :class:`Hub` (every client) or a reply to one client.
"""

from __future__ import annotations

import asyncio
import collections
import logging
import math
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from sati.engine.actions.registry import REGISTRY, describe, menus
from sati.engine.types import State
from sati.gui import scene_commands as sc
from sati.gui.action_story import ActionStory, LogLine, is_operator_outcome
from sati.gui.collision_parts import collision_parts
from sati.gui.messages import Message
from sati.gui.snapshot import object_dict, to_plain
from sati.gui.urdf_model import UrdfModel
from sati.tasks.panel import TaskPanel

log = logging.getLogger("sati.gui")

#: Where the held object's box is drawn (under the boxes, so the boxes toggle hides it too).
HELD_PATH = f"{sc.OBJECTS}/__held__"
#: Tool frames of the hands (the point between the fingertips), for finding the held body.
HAND_FRAMES = ("left_hand", "right_hand")

def _menu_checks() -> dict[str, tuple[tuple[str, Callable[[str], dict] | None], ...]]:
    """Menu items per state, and the feasibility question for each (None: always offered),
    from the engine's action registry. The question's arguments are built from the clicked
    object's id."""
    table: dict[str, tuple[tuple[str, Callable[[str], dict] | None], ...]] = {}
    for state, names in menus().items():
        items: list[tuple[str, Callable[[str], dict] | None]] = []
        for name in names:
            action = REGISTRY.get(name)
            if action is None or state == State.EXECUTING:
                items.append((name, None))
            elif action.needs_object is None:
                items.append((name, None if action.fields else (lambda oid: {})))
            else:
                items.append((name, lambda oid, a=action: {a.needs_object: oid, **a.menu_args}))
        table[state.value] = tuple(items)
    return table


#: Menu items per state, and the feasibility question for each (None: always offered).
MENU_CHECKS = _menu_checks()


class Hub(Protocol):
    """What the bridge needs of the server: sending to every browser."""

    def broadcast(self, message: dict | bytes, *, droppable: bool = False) -> None: ...


@dataclass(frozen=True)
class BridgeParams:
    """Settings of the bridge.

    Attributes:
        joint_rate_hz: how often joint states are read and, when they changed, sent (Hz).
        progress_period_s: progress events are forwarded at most this often (s).
        preview_fps: frames per second of the plan-preview ghost animation.
        preview_max_frames: a preview longer than this is sampled more coarsely.
        action_timeout_s: how long to wait for one action's result before reporting it lost.
        log_history: log lines kept for browsers that connect later.
        scene: the scene name, used to draw the table when the session does not expose it.
        style: drawing settings.
        recorded_cloud: (world points (N, 3), uint8 colours (N, 3)) of a recorded cloud
            (``sati run --cloud``), drawn instead of the session's simulated camera cloud.
    """

    joint_rate_hz: float = 30.0
    progress_period_s: float = 0.1
    preview_fps: float = 25.0
    preview_max_frames: int = 200
    action_timeout_s: float = 600.0
    log_history: int = 200
    scene: str = "default"
    style: sc.SceneStyle = field(default_factory=sc.SceneStyle)
    recorded_cloud: tuple[np.ndarray, np.ndarray] | None = None


class SessionBridge:
    """Draws the session's world for browsers and carries out their requests."""

    def __init__(self, session: Any, hub: Hub, params: BridgeParams = BridgeParams()) -> None:
        """Loads the robot's URDF for drawing; subscribe happens in :meth:`start`."""
        self.session = session
        self.hub = hub
        self.params = params
        self.model = UrdfModel.load(session.robot_urdf)
        self._robot_frames = [sc.encode(c) for c in sc.robot_objects(self.model)]
        self._static_frames = [sc.encode(c) for c in self._table_commands()]
        self._cloud_frames: list[bytes] = []
        self._object_frames: list[bytes] = []
        self._drawn_ids: set[str] = set()
        self._objects: list[dict] = []
        self._transforms: dict | None = None
        self._last_joints: dict[str, float] = {}
        self.log_lines: collections.deque = collections.deque(maxlen=params.log_history)
        self._queries = ThreadPoolExecutor(2, thread_name_prefix="sati-gui-query")
        self._waits = ThreadPoolExecutor(2, thread_name_prefix="sati-gui-wait")
        self._loop: asyncio.AbstractEventLoop | None = None
        self._unsubscribe: Callable[[], None] | None = None
        self._tasks: list[asyncio.Task] = []
        self._last_progress = 0.0
        self._held_body: str | None = None
        self._held_frames: list[bytes] = []
        self._progress_floor = 0.0
        self.speed_scaling = 1.0
        self.tasks = TaskPanel(session)  # goals, suggestions, supervised sequences (sati.tasks)
        self.story = ActionStory(self._name_of, lambda: (self._held() or {}).get("name"), self._last_done)

    # ----------------------------------------------------------------- life cycle
    async def start(self) -> None:
        """Subscribes to engine events, draws the current world and starts the joint stream."""
        self._loop = asyncio.get_running_loop()
        self._unsubscribe = self.session.subscribe(self._on_engine_event)
        await self._refresh_objects(await self._call(self.session.objects))
        await self._refresh_cloud()
        self._tasks.append(asyncio.create_task(self._joint_stream(), name="sati-gui-joints"))

    async def stop(self) -> None:
        """Unsubscribes and stops the joint stream; the session is left open."""
        if self._unsubscribe is not None:
            self._unsubscribe()
            self._unsubscribe = None
        for t in self._tasks:
            t.cancel()
        self._queries.shutdown(wait=False, cancel_futures=True)
        self._waits.shutdown(wait=False, cancel_futures=True)

    # ----------------------------------------------------------------- what a new browser gets
    def welcome(self) -> dict:
        """State, objects and recent log for a browser that has just connected."""
        return {
            "state": self._state(),
            "held": self._held(),
            "can_undo": self._can_undo(),
            "speed": self.speed_scaling,
            "objects": self._objects,
            "log": list(self.log_lines),
            "robot_links": [p for p in sc.robot_transforms(self.model, {})[0]],
            "table": self._table_top(),
            "actions": describe(),
        }

    def scene_frames(self) -> list[bytes]:
        """Every meshcat command (encoded) that draws the current scene from nothing."""
        return (self._robot_frames + self._static_frames + self._cloud_frames + self._object_frames
                + self._held_frames)

    def transforms_message(self) -> dict | None:
        """The latest joint transforms message, or None before the first."""
        return self._transforms

    # ----------------------------------------------------------------- browser requests
    async def handle(self, msg: Message, reply: Callable[[dict], None]) -> None:
        """Carries out one validated request (control already checked by the server)."""
        rid = msg.get("request_id")
        if msg.type == "menu":
            reply({"type": "menu", "request_id": rid, **await self._menu(msg.get("object_id"))})
        elif msg.type == "feasibility":
            reply({"type": "feasibility", "request_id": rid, "action": msg.get("action"), "args": msg.get("args"),
                   **await self._verdict(msg.get("action"), msg.get("args"))})
        elif msg.type == "preview":
            reply({"type": "preview", "request_id": rid, **await self._preview(msg.get("action"), msg.get("args"))})
        elif msg.type == "action":
            await self._action(msg.get("action"), msg.get("args"), rid, msg.get("plan"))
        elif msg.type == "task":
            reply({**await self._call(self.tasks.handle, msg.get("command"), msg.get("goal")), "request_id": rid})
        elif msg.type == "speed":
            self._set_speed(float(msg.get("scaling")))
        elif msg.type == "perceive":
            await self._guarded("perceive", self.session.perceive)
        elif msg.type == "reset_scene":
            await self._guarded("reset_scene", self.session.reset_scene)
            self.hub.broadcast({"type": "state", "state": self._state(), "held": self._held(),
                                "can_undo": self._can_undo()})
            await self._refresh_objects(await self._call(self.session.objects))
            await self._refresh_cloud()

    def _set_speed(self, scaling: float) -> None:
        """The arm's speed for the next motions, as a fraction of full speed."""
        motion = getattr(self.session, "motion", None)
        if motion is None or not hasattr(motion, "speed_scaling"):
            self._error("speed", "unsupported", "this engine cannot change the arm's speed")
            return
        motion.speed_scaling = scaling
        self.speed_scaling = scaling
        self.hub.broadcast({"type": "speed", "scaling": scaling})
        self.add_log("info", f"Speed set to {round(scaling * 100)} % for the next motions")

    async def _menu(self, object_id: str) -> dict:
        state = self._state()
        checks = MENU_CHECKS.get(state, ())
        known = any(o["id"] == object_id for o in self._objects)
        items = []
        for action, question in checks:
            if question is None or not known:
                ok, reason = known or question is None, "" if known else f"no object {object_id!r}"
            else:
                verdict = await self._verdict(action, question(object_id))
                items.append({"action": action, **verdict})
                continue
            items.append({"action": action, "ok": ok, "reason": reason})
        return {"object_id": object_id, "state": state, "items": items}

    async def _feasibility(self, action: str, args: dict) -> tuple[bool, str]:
        if action == "stop":
            return True, ""
        try:
            ok, reason = await self._call(self.session.feasibility, action, **args)
            return bool(ok), str(reason or "")
        except TypeError:
            return True, ""  # the engine cannot judge this action without more arguments
        except Exception as e:  # noqa: BLE001 - a failed question is an answer, not a crash
            return False, _reason(e)

    async def _verdict(self, action: str, args: dict) -> dict:
        """The dialog's verdict: planned as the action will plan it, kept under ``plan_id`` so
        that Confirm runs that plan (see sati.engine.plan_cache)."""
        check = getattr(self.session, "check_plan", None)
        if check is None or action == "stop":
            ok, reason = await self._feasibility(action, args)
            return {"ok": ok, "reason": reason, "plan_id": None,
                    "collision": self._collision(None, reason) if not ok else None}
        try:
            verdict = await self._call(check, action, **args)
        except Exception as e:  # noqa: BLE001 - a failed question is an answer, not a crash
            return {"ok": False, "reason": _reason(e), "plan_id": None, "collision": self._collision(None, _reason(e))}
        error = {"collisions": list(verdict.collisions)}
        return {"ok": bool(verdict.ok), "reason": str(verdict.reason or ""), "plan_id": verdict.plan_id,
                "collision": None if verdict.ok else self._collision(error, verdict.reason)}

    async def _preview(self, action: str, args: dict) -> dict:
        try:
            trajectories = await self._call(self.session.preview, action, **args)
        except Exception as e:  # noqa: BLE001
            return {"ok": False, "reason": _reason(e), "links": [], "frames": [], "dt": 0.0}
        links, frames, dt = self._preview_frames(trajectories)
        return {"ok": True, "reason": "", "links": links, "frames": frames, "dt": dt}

    def _preview_frames(self, trajectories: list) -> tuple[list[str], list[list[list[float]]], float]:
        base = dict(self._last_joints)
        samples: list[dict[str, float]] = []
        total = sum(float(np.asarray(t.times)[-1]) for t in trajectories if len(t.times))
        dt = max(1.0 / self.params.preview_fps, total / self.params.preview_max_frames)
        for traj in trajectories:
            times = np.asarray(traj.times, dtype=float)
            pos = np.asarray(traj.positions, dtype=float).reshape(len(times), -1)
            if not len(times):
                continue
            for t in np.arange(0.0, times[-1] + dt / 2, dt):
                q = [np.interp(t, times, pos[:, j]) for j in range(pos.shape[1])]
                base.update(zip(traj.joint_names, q))
                samples.append(dict(base))
        links = [p.rsplit("/", 1)[1] for p in sc.robot_transforms(self.model, {})[0]]
        return links, [sc.robot_transforms(self.model, s)[1] for s in samples], dt

    async def _action(self, action: str, args: dict, rid: int | None, plan: str | None = None) -> None:
        if action == "stop":
            if self._state() == "executing":
                self.add_log("info", "Stop pressed: the arm stops and returns")
            await self._guarded("stop", self.session.stop)
            return
        if action == "undo" and self._state() == "executing":
            # Undo mid-action: the engine stops the running action and reverts it; the running
            # action's own result reports the outcome.
            self.add_log("info", "Undo pressed during the action: it stops and is reverted")
            await self._guarded("undo", self.session.undo)
            return
        try:
            kept = {"plan": plan} if plan is not None else {}
            handle = await self._call(self.session.start, action, **kept, **args)
        except Exception as e:  # noqa: BLE001 - refused before it started: tell the operator
            self._error(action, "refused", _reason(e))
            return
        self.hub.broadcast({"type": "action_accepted", "action": action, "args": args, "request_id": rid,
                            "time": time.time()})
        result = await asyncio.get_running_loop().run_in_executor(
            self._waits, _wait_result, handle, self.params.action_timeout_s)
        plain = to_plain(result)
        if isinstance(result, Exception):
            plain = {"action": action, "ok": False, "error": {"code": "lost", "message": _reason(result)}}
        self.hub.broadcast({"type": "action_result", "request_id": rid, "action": action,
                            "args": args, "result": plain, "state": self._state(), "held": self._held(),
                            "can_undo": self._can_undo(), "by_operator": is_operator_outcome(plain),
                            "collision": self._collision(plain.get("error"), (plain.get("error") or {}).get("message", ""))
                            if not plain.get("ok") else None})
        # a refusal ends without action_finished: its engine line is told now, not with the next event
        self._send_lines(self.story.flush(), time.time())

    async def _guarded(self, what: str, fn: Callable, *args: Any) -> Any:
        try:
            return await self._call(fn, *args)
        except Exception as e:  # noqa: BLE001
            self._error(what, "failed", _reason(e))
            return None

    async def _call(self, fn: Callable, *args: Any, **kwargs: Any) -> Any:
        return await asyncio.get_running_loop().run_in_executor(self._queries, lambda: fn(*args, **kwargs))

    # ----------------------------------------------------------------- engine events
    def _on_engine_event(self, event: Any) -> None:
        """Engine thread: hand the event to the loop."""
        loop = self._loop
        if loop is not None and not loop.is_closed():
            loop.call_soon_threadsafe(self._dispatch, event)

    def _dispatch(self, event: Any) -> None:
        kind, data = str(event.kind), to_plain(event.data)
        if kind == "objects":
            asyncio.ensure_future(self._after_perception(data.get("objects", [])))
        elif kind == "state":
            self._send_lines(self.story.flush(), event.time)
            self.hub.broadcast({"type": "state", "state": data.get("state"), "previous": data.get("previous"),
                                "held": self._held(), "can_undo": self._can_undo()})
            self._track_held()
        elif kind == "log":
            self._send_lines(self.story.engine_line(data.get("level", "info"), data.get("message", "")), event.time)
        elif kind == "error":
            # An action's failure is told once, by its outcome line and the result's window.
            log.debug("engine error event: %s", data)
        elif kind == "progress":
            self._progress(data, event.time)
        elif kind == "action_started":
            self._progress_floor = 0.0
            self._send_lines(self.story.started(data.get("action", ""), data.get("args") or {}), event.time)
            self.hub.broadcast({"type": kind, "time": event.time, **data})
        elif kind == "action_finished":
            self._send_lines(self.story.finished(data.get("action", ""), data.get("result") or {}), event.time)
            self.hub.broadcast({"type": kind, "time": event.time, "can_undo": self._can_undo(), **data})
        else:
            self.hub.broadcast({"type": "event", "kind": kind, "data": data, "time": event.time})

    def _progress(self, data: dict, when: float) -> None:
        """Forwards progress, never going back: phases and retries restart the engine's count."""
        fraction = max(self._progress_floor, min(1.0, float(data.get("fraction", 0.0))))
        self._progress_floor = fraction
        now = time.monotonic()
        if now - self._last_progress >= self.params.progress_period_s or fraction >= 1:
            self._last_progress = now
            self.hub.broadcast({"type": "progress", "time": when, **data, "fraction": fraction}, droppable=True)

    def add_log(self, level: str, message: str, when: float | None = None) -> None:
        """Appends a line to the log panel of every browser (and the history)."""
        self._send_lines([*self.story.flush(), LogLine(level, message)], when)

    def _send_lines(self, lines: list[LogLine], when: float | None) -> None:
        for ln in lines:
            line = {"type": "log", "time": when or time.time(), "level": ln.level, "message": ln.message,
                    "replaces": ln.replaces}
            if ln.replaces and self.log_lines:
                self.log_lines.pop()
            self.log_lines.append(line)
            self.hub.broadcast(line)

    def _error(self, action: str, code: str, message: str) -> None:
        self.hub.broadcast({"type": "error", "time": time.time(), "action": action, "code": code,
                            "message": message})
        self.add_log("error", f"{action}: {message}")

    async def _after_perception(self, objects: list) -> None:
        await self._refresh_objects(objects if objects else await self._call(self.session.objects))
        await self._refresh_cloud()

    # ----------------------------------------------------------------- drawing
    async def _refresh_objects(self, objects: list) -> None:
        plain = [o if isinstance(o, dict) else object_dict(o) for o in objects]
        views = [_ObjectView(**{k: o[k] for k in ("id", "position", "orientation", "size", "color")}) for o in plain]
        cmds = sc.object_updates(self._drawn_ids, views, self.params.style)
        self._drawn_ids = {v.id for v in views}
        self._objects = [object_dict(_Named(o)) for o in plain]
        frames = [sc.encode(c) for c in cmds]
        self._object_frames = [sc.encode(c) for v in views for c in sc.object_commands(v, self.params.style)]
        for f in frames:
            self.hub.broadcast(f)
        self.hub.broadcast({"type": "objects", "objects": self._objects})

    async def _refresh_cloud(self) -> None:
        try:
            xyz, rgb = self.params.recorded_cloud or await self._call(self.session.cloud)
            table = await self._call(self.session.table)
        except Exception as e:  # noqa: BLE001 - no perception yet: draw nothing
            log.info("no cloud to draw yet: %s", e)
            return
        cmds = []
        table_z = float(table["centroid"][2]) if table and table.get("centroid") else None
        if xyz is not None and len(xyz):
            cmds.append(sc.cloud_object(xyz, rgb, self.params.style, table_z=table_z))
        if table and table.get("hull"):
            cmds.append(sc.hull_object(table["hull"], table.get("normal", (0, 0, 1)), self.params.style))
        self._cloud_frames = [sc.encode(c) for c in cmds]
        for f in self._cloud_frames:
            self.hub.broadcast(f)

    async def _joint_stream(self) -> None:
        period = 1.0 / self.params.joint_rate_hz
        while True:
            started = time.perf_counter()
            try:
                joints = self.session.joint_state()
                if _changed(joints, self._last_joints) or self._transforms is None:
                    self._last_joints = dict(joints)
                    paths, matrices = sc.robot_transforms(self.model, joints)
                    held = self._held_matrix()
                    if held is not None:
                        paths, matrices = [*paths, HELD_PATH], [*matrices, held]
                    self._transforms = {"type": "transforms", "paths": paths, "matrices": matrices,
                                        "time": time.time()}
                    self.hub.broadcast(self._transforms, droppable=True)
            except Exception:
                log.exception("reading joint states failed")
            await asyncio.sleep(max(0.0, period - (time.perf_counter() - started)))

    def _track_held(self) -> None:
        """Draws the held object's box where the simulation has it (renderer-only truth).

        Perception does not see an object in the hand, so the box follows the simulated body
        nearest to a hand's tool frame; it goes when the hand is empty.
        """
        held, sim = self.session.held, getattr(self.session, "sim", None)
        if held is None or sim is None or not hasattr(sim, "object_pose"):
            if self._held_body is not None:
                self._held_body = None
                self._held_frames = []
                self.hub.broadcast(sc.encode(sc.delete(HELD_PATH)))
            return
        if self._held_body is not None:
            return
        try:
            poses = self.model.forward_kinematics(self.session.joint_state())
            hands = [poses[t][:3, 3] for t in HAND_FRAMES if t in poses]
            self._held_body = min(sim.object_names(), key=lambda n: min(
                math.dist(sim.object_pose(n)[0], h) for h in hands))
        except Exception:  # noqa: BLE001 - no ground truth: the held box is not drawn
            return
        view = _ObjectView("held", held.position, held.orientation, held.size, held.color)
        cmd = sc.object_commands(view, self.params.style)[0]
        cmd["path"] = HELD_PATH
        self._held_frames = [sc.encode(cmd)]
        self.hub.broadcast(self._held_frames[0])
        self._last_joints = {}  # send the transforms (with the held box) at the next tick

    def _held_matrix(self) -> list[float] | None:
        if self._held_body is None:
            return None
        try:
            position, orientation = self.session.sim.object_pose(self._held_body)
        except Exception:  # noqa: BLE001
            return None
        return sc.column_major(sc.pose_matrix(position, orientation))

    def _table_commands(self) -> list[dict]:
        top = self._table_top()
        if top is None:
            return []
        return sc.table_object(top["center_xy"], top["size"], top["top_z"], self.params.style)

    def _table_top(self) -> dict | None:
        spec = getattr(getattr(self.session, "sim", None), "scene", None)
        table = getattr(spec, "table", None)
        if table is None:
            try:
                from sati.sim.scene import load_scene

                table = load_scene(self.params.scene).table
            except Exception:  # noqa: BLE001 - no scene file: the table is not drawn
                return None
        return {"center_xy": list(table.center_xy), "size": list(table.size), "top_z": float(table.top_z)}

    def _state(self) -> str:
        return str(to_plain(self.session.state))

    def _collision(self, error: dict | None, reason: str) -> dict:
        held = self._held()
        ids = [o["id"] for o in self._objects] + ([held["id"]] if held else [])
        return collision_parts(error, reason, self.model.links, ids).as_dict()

    def _can_undo(self) -> bool:
        return bool(getattr(self.session, "history", None)) or self._state() == "executing"

    def _last_done(self) -> str | None:
        history = getattr(self.session, "history", None)
        return str(history[-1].action) if history else None

    def _name_of(self, object_id: str) -> str:
        held = self._held()
        if held is not None and held.get("id") == object_id:
            return str(held.get("name"))
        return next((str(o["name"]) for o in self._objects if o["id"] == object_id), object_id)

    def _held(self) -> dict | None:
        held = self.session.held
        return object_dict(held) if held is not None else None


@dataclass(frozen=True)
class _ObjectView:
    id: str
    position: tuple
    orientation: tuple
    size: tuple
    color: tuple


class _Named:
    def __init__(self, d: dict) -> None:
        self.__dict__.update(d)


def _changed(a: dict[str, float], b: dict[str, float], tol: float = 1e-5) -> bool:
    if a.keys() != b.keys():
        return True
    return any(abs(float(a[k]) - float(b[k])) > tol for k in a)


def _wait_result(handle: Any, timeout: float) -> Any:
    try:
        return handle.result(timeout)
    except Exception as e:  # noqa: BLE001 - returned, then reported to the operator
        return e


def _reason(e: BaseException) -> str:
    msg = getattr(e, "message", None) or str(e) or type(e).__name__
    return str(msg)
