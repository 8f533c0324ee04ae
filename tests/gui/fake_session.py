"""A stand-in for sati.engine.Session for the GUI tests that need no robot physics.

It keeps the Session's interface (docs/gui.md) with a few boxes on a table, a synthetic cloud
and arm motions that interpolate joint positions in a worker thread, so that rendering,
picking, menus, markers, validation, security and multi-tab control are tested in a real
browser without the core. The end-to-end tests (test_gui_engine.py) use the real Session.
"""

from __future__ import annotations

import math
import threading
import time
from concurrent.futures import Future
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from sati.engine.types import ActionError, ActionResult, Event, PerceivedObject, State
from sati.sim.robot import DUAL_PANDA_URDF

READY = {
    "left": (0.10, -1.00, 1.60, -2.60, 0.45, 2.00, 0.785),
    "right": (-0.10, -1.00, -1.60, -2.60, -0.45, 2.00, 0.785),
}
REACH_X = 0.82  #: beyond this the fake says "out of reach of both arms"
TABLE_Z = 0.75


def _yaw_quat(yaw: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))


def default_objects() -> list[PerceivedObject]:
    spec = [
        ("obj-1", "red box", (0.55, 0.22), 0.3, (0.05, 0.05, 0.05), (0.85, 0.15, 0.12)),
        ("obj-2", "green cylinder", (0.62, -0.05), 0.0, (0.06, 0.06, 0.09), (0.2, 0.7, 0.25)),
        ("obj-3", "blue box", (0.50, -0.25), -0.4, (0.06, 0.04, 0.04), (0.15, 0.3, 0.85)),
        ("obj-4", "long yellow box", (0.72, 0.10), 1.2, (0.24, 0.03, 0.03), (0.9, 0.8, 0.1)),
        ("obj-5", "far purple box", (0.86, -0.30), 0.0, (0.05, 0.05, 0.05), (0.6, 0.2, 0.7)),
    ]
    return [PerceivedObject(i, n, (x, y, TABLE_Z + s[2] / 2), _yaw_quat(yaw), s, c, 500)
            for i, n, (x, y), yaw, s, c in spec]


@dataclass
class _Handle:
    future: Future

    def done(self) -> bool:
        return self.future.done()

    def result(self, timeout: float | None = None) -> ActionResult:
        return self.future.result(timeout)


class _Sim:
    def __init__(self, session: FakeSession) -> None:
        self._s = session

    def object_names(self) -> list[str]:
        return [o.name for o in self._s._objects]

    def object_pose(self, name: str):
        for o in self._s._objects:
            if o.name == name:
                return o.position, o.orientation
        if self._s.held is not None and self._s.held.name == name:
            return self._s.held.position, self._s.held.orientation
        raise KeyError(name)


class FakeSession:
    """Session-shaped fake: see the module docstring."""

    def __init__(self, motion_s: float = 0.8) -> None:
        self.robot_urdf = Path(DUAL_PANDA_URDF)
        self.motion_s = motion_s
        self.state = State.READY
        self.held: PerceivedObject | None = None
        self.history: list = []
        self._objects = default_objects()
        self._joints = {f"{side}_panda_joint{i + 1}": q for side in READY for i, q in enumerate(READY[side])}
        self._joints.update({f"{s}_panda_finger_joint{k}": 0.04 for s in READY for k in (1, 2)})
        self._lock = threading.Lock()
        self._subs: list = []
        self._stop = threading.Event()
        self.sim = _Sim(self)
        self.calls: list[tuple[str, dict]] = []

    # -------------------------------------------------------------- queries
    def objects(self) -> list[PerceivedObject]:
        return list(self._objects)

    def perceive(self) -> list[PerceivedObject]:
        self._emit("objects", {"objects": [o.__dict__ for o in self._objects]})
        return self.objects()

    def table(self) -> dict:
        hull = [[0.36, -0.49, TABLE_Z], [0.89, -0.49, TABLE_Z], [0.89, 0.49, TABLE_Z], [0.36, 0.49, TABLE_Z]]
        return {"hull": hull, "normal": [0, 0, 1], "centroid": [0.625, 0, TABLE_Z]}

    def cloud(self):
        rng = np.random.default_rng(0)
        xy = rng.uniform([0.36, -0.49], [0.89, 0.49], size=(20000, 2))
        xyz = np.column_stack([xy, np.full(len(xy), TABLE_Z)]).astype(np.float32)
        rgb = np.tile(np.array([[158, 133, 107]], np.uint8), (len(xy), 1))
        return xyz, rgb

    def joint_state(self) -> dict[str, float]:
        with self._lock:
            return dict(self._joints)

    def subscribe(self, callback):
        self._subs.append(callback)
        return lambda: self._subs.remove(callback) if callback in self._subs else None

    def feasibility(self, action: str, **args) -> tuple[bool, str]:
        x = args.get("x")
        if x is None and "id" in args:
            x = self._find(args["id"]).position[0]
        if x is not None and x > REACH_X:
            name = self.held.name if action == "place" and self.held else self._find(args.get("id", args.get("target_id", ""))).name
            return False, f"{name} is out of reach of both arms"
        return True, ""

    def preview(self, action: str, **args):
        names = [f"left_panda_joint{i}" for i in range(1, 8)]
        start = np.array(READY["left"])
        goal = start + np.array([0.4, 0.5, 0, 0.6, 0, -0.3, 0])
        times = np.linspace(0, 1.0, 11)
        return [_Traj(names, np.array([start + (goal - start) * t for t in times]), times)]

    # -------------------------------------------------------------- actions
    def start(self, action: str, **args) -> _Handle:
        if self.state == State.EXECUTING and action != "undo":
            raise RuntimeError("an action is already running")
        self.calls.append((action, args))
        fut: Future = Future()
        threading.Thread(target=self._run, args=(action, args, fut), daemon=True).start()
        return _Handle(fut)

    def stop(self) -> None:
        self._stop.set()

    def undo(self) -> ActionResult:
        """As the engine: during an action, stop it and revert it; else undo the last one."""
        if self.state == State.EXECUTING:
            self.calls.append(("undo", {"during": True}))
            self._stop.set()
            return ActionResult("undo", True)
        return self.start("undo").result(30)

    def reset_scene(self) -> None:
        self._objects = default_objects()
        self.held = None
        self._set_state(State.READY)
        self.perceive()

    def close(self) -> None:
        self._subs.clear()

    def _run(self, action: str, args: dict, fut: Future) -> None:
        previous = self.state
        ok, reason = self.feasibility(action, **args)
        self._emit("action_started", {"action": action, "args": args})
        if not ok:
            err = ActionError("unreachable", reason)
            self._emit("error", {"action": action, "code": err.code, "message": err.message})
            fut.set_result(ActionResult(action, False, err, args=args))
            return
        self._stop.clear()  # before the state says executing: a Stop may follow at once
        self._set_state(State.EXECUTING)
        interrupted = not self._move()
        if interrupted:
            self._set_state(previous)
            err = ActionError("interrupted", f"{action} was stopped")
            self._emit("error", {"action": action, "code": err.code, "message": err.message})
            fut.set_result(ActionResult(action, False, err, args=args))
            return
        self._apply(action, args)
        self._emit("objects", {"objects": [o.__dict__ for o in self._objects]})
        self._set_state(State.TOOLED if self.held is not None else State.READY)
        result = ActionResult(action, True, None, arm="left", attempts=1, args=args)
        self.history.append(result)
        self._emit("action_finished", {"action": action, "ok": True, "result": result})
        fut.set_result(result)

    def _move(self) -> bool:
        start = time.monotonic()
        base = np.array(READY["left"])
        while (t := (time.monotonic() - start) / self.motion_s) < 1.0:
            if self._stop.is_set():
                return False
            q = base + math.sin(math.pi * t) * np.array([0.5, 0.6, 0, 0.7, 0, -0.4, 0])
            with self._lock:
                self._joints.update({f"left_panda_joint{i + 1}": float(v) for i, v in enumerate(q)})
            self._emit("progress", {"action": "move", "fraction": t, "phase": "moving"})
            time.sleep(0.005)
        with self._lock:
            self._joints.update({f"left_panda_joint{i + 1}": v for i, v in enumerate(READY["left"])})
        return True

    def _apply(self, action: str, args: dict) -> None:
        if action == "pick":
            self.held = self._find(args["id"])
            self._objects = [o for o in self._objects if o.id != self.held.id]
        elif action in ("place", "stack") and self.held is not None:
            h = self.held
            if action == "place":
                pos = (args["x"], args["y"], TABLE_Z + h.size[2] / 2)
                q = _yaw_quat(args["yaw"])
            else:
                on = self._find(args["on_id"])
                pos = (on.position[0], on.position[1], on.position[2] + on.size[2] / 2 + h.size[2] / 2)
                q = _yaw_quat(on.yaw + args["orientation"] * math.pi / 2)
            self._objects.append(replace(h, position=pos, orientation=q))
            self.held = None
        elif action == "push":
            o = self._find(args["id"])
            moved = replace(o, position=(args["x"], args["y"], o.position[2]), orientation=_yaw_quat(args["yaw"]))
            self._objects = [moved if x.id == o.id else x for x in self._objects]
        elif action == "undo" and self.held is not None:
            self._objects.append(self.held)
            self.held = None

    def _find(self, oid: str) -> PerceivedObject:
        for o in self._objects:
            if o.id == oid:
                return o
        raise KeyError(f"no object {oid!r}")

    def _set_state(self, state: State) -> None:
        previous, self.state = self.state, state
        self._emit("state", {"state": state.value, "previous": previous.value})

    def _emit(self, kind: str, data: dict) -> None:
        for cb in list(self._subs):
            cb(Event(kind, data))


@dataclass(frozen=True)
class _Traj:
    joint_names: list
    positions: np.ndarray
    times: np.ndarray
