"""The engine's view of the core's planner: the robot, the planning scene built from the world
model (never from the simulator), and plans for one arm at a time.

The scene is kept in sync incrementally: only boxes that appeared, moved or vanished since the
last update are sent. When the core restarts (its ``generation`` changes) the robot is loaded
again and the scene and attached objects are sent again from scratch.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from sati.engine.poses import Pose
from sati.engine.types import PerceivedObject
from sati.engine.world_model import WorldModel
from sati.errors import CoreError
from sati.sim.trajectory import JointTrajectory

#: Core error codes that mean "no motion found", as opposed to a broken request.
PLANNING_CODES = ("unreachable", "start_in_collision", "goal_in_collision", "timeout")
#: Fraction of the URDF velocity limits, and the acceleration limit (rad/s^2), while carrying.
CARRY_VELOCITY_SCALING = 0.5
CARRY_MAX_ACCELERATION = 1.5
#: The point-cloud obstacle's id in the core's scene (``engine/clutter.py``).
CLUTTER_ID = "clutter"
#: Thickness of the table slab in the planning scene, below the perceived plane (m).
TABLE_THICKNESS = 0.05


class PlanningFailed(Exception):
    """The core found no motion; ``code`` is one of PLANNING_CODES."""

    def __init__(self, code: str, message: str) -> None:
        super().__init__(message)
        self.code = code
        self.message = message


@dataclass(frozen=True)
class _Attached:
    side: str
    obj: PerceivedObject
    t_hand_obj: Pose


class PlanObserver(Protocol):
    """What :attr:`MotionPlanner.observer` is called with: each call gets the planning it may
    run (``plan``, ``solve``) and returns its result or raises as the planning would."""

    def plan_to_pose(self, side: str, pose: Pose, start: dict[str, float],
                     plan: Callable[[], JointTrajectory]) -> JointTrajectory: ...

    def ik(self, side: str, pose: Pose, start: dict[str, float],
           solve: Callable[[], dict[str, float]]) -> dict[str, float]: ...

    def blockers(self, pairs: list[str]) -> None: ...


class MotionPlanner:
    """Plans for the robot through the core; see the module docstring."""

    def __init__(self, core: Any, urdf: Path, srdf: Path | None = None, *, padding: float = 0.01,
                 clutter_voxel: float = 0.02) -> None:
        self.core = core
        self.clutter_voxel = clutter_voxel
        self.urdf = Path(urdf)
        self.srdf = Path(srdf) if srdf is not None else self.urdf.with_suffix(".srdf")
        self.padding = padding
        #: The operator's speed setting: a factor (0, 1] on every planned motion's velocity limits.
        self.speed_scaling = 1.0
        self.robot: dict[str, Any] = {}
        self._variables: set[str] = set()
        self._generation: int | None = None
        self._scene: dict[str, tuple] = {}
        self._attached: dict[str, _Attached] = {}
        self._clutter: np.ndarray = np.zeros((0, 3))
        #: Sees every pose plan, collision-checked IK and blocker query, and may answer a pose
        #: plan itself (the plan keeper: ``engine/plan_cache.py``); None plans directly.
        self.observer: PlanObserver | None = None

    # -- robot and scene -------------------------------------------------------------------------

    def ensure_robot(self) -> None:
        """Loads the robot into the core unless this core generation already has it."""
        generation = getattr(self.core, "generation", 0)
        if self._generation == generation:
            return
        self.robot = self.core.request("load_robot", {"urdf": str(self.urdf), "srdf": str(self.srdf)}, timeout=120.0)
        self._variables = {j["name"] for j in self.robot["joints"]}
        self._generation = getattr(self.core, "generation", 0)
        # A new core has an empty scene: send it the boxes and attached objects it had before.
        attached, self._attached = self._attached, {}
        self.core.request("set_scene", {"clear": True, "padding": self.padding,
                                        "objects": [_box(i, *box) for i, box in self._scene.items()]})
        for a in attached.values():
            self.attach(a.side, a.obj, a.t_hand_obj)
        if len(self._clutter):
            self.core.request("set_scene", {"objects": [_points(CLUTTER_ID, self._clutter, self.clutter_voxel)]})

    def sync_scene(self, world: WorldModel, ignore: tuple[str, ...] = ()) -> None:
        """Makes the core's scene the world model's table and objects, less ``ignore``.

        The held object stays attached to its hand; it is not a world box.
        """
        self.ensure_robot()
        wanted: dict[str, tuple] = {}
        if world.table is not None:
            wanted["table"] = _table_box(world)
        for obj in world.objects():
            if obj.id not in ignore and obj.id not in self._attached:
                wanted[obj.id] = (tuple(obj.size), tuple(obj.position), tuple(obj.orientation))
        remove = [i for i in self._scene if i not in wanted]
        changed = [i for i, box in wanted.items() if self._scene.get(i) != box]
        if not remove and not changed:
            return
        self._request("set_scene", {
            "padding": self.padding,
            "remove": remove,
            "objects": [_box(i, *wanted[i]) for i in changed],
        })
        self._scene = wanted

    def set_clutter(self, points: np.ndarray) -> None:
        """Makes the point-cloud obstacle (``engine/clutter.py``) these points; none removes it."""
        self.ensure_robot()
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        if len(points):
            self._request("set_scene", {"objects": [_points(CLUTTER_ID, points, self.clutter_voxel)]})
        elif len(self._clutter):
            self._request("set_scene", {"remove": [CLUTTER_ID]})
        self._clutter = points

    @property
    def clutter(self) -> np.ndarray:
        """The point-cloud obstacle's points the core has, (K, 3) (world frame)."""
        return self._clutter.copy()

    def link_segments(self, joint_state: dict[str, float], *,
                      also: tuple[str, ...] = ()) -> tuple[list[tuple[np.ndarray, np.ndarray]], dict[str, Pose]]:
        """The robot at ``joint_state`` as segments joining the origins of adjacent links (the
        pairs the robot description's collision matrix calls Adjacent), world frame, and the
        world poses of the links named in ``also`` — one forward-kinematics request for both."""
        self.ensure_robot()
        adjacent = [(p["link1"], p["link2"]) for p in self.robot.get("disabled_pair_list", [])
                    if p.get("reason") == "Adjacent"]
        links = sorted({name for pair in adjacent for name in pair} | set(also))
        if not links:
            return [], {}
        poses = self._request("fk", {"state": self._state(joint_state), "links": links})["poses"]
        origin = {name: np.asarray(pose["position"], dtype=float) for name, pose in poses.items()}
        wanted = {name: Pose(tuple(poses[name]["position"]), tuple(poses[name]["orientation"]))
                  for name in also if name in poses}
        return [(origin[a], origin[b]) for a, b in adjacent if a in origin and b in origin], wanted

    @contextlib.contextmanager
    def padding_of(self, padding: float) -> Iterator[None]:
        """Within the block, every box is grown by ``padding`` instead (for motions in contact
        with the table, such as a push or a tool sliding just above it)."""
        self.ensure_robot()
        previous = self.padding
        self.padding = padding
        self._request("set_scene", {"padding": padding})
        try:
            yield
        finally:
            self.padding = previous
            self._request("set_scene", {"padding": previous})

    def attach(self, side: str, obj: PerceivedObject, t_hand_obj: Pose) -> None:
        """Attaches the held object's box to ``side``'s hand (it moves with it and is checked
        against the world and the rest of the robot)."""
        self.ensure_robot()
        if obj.id in self._scene:
            self._request("set_scene", {"remove": [obj.id]})
            del self._scene[obj.id]
        link = f"{side}_hand"
        self._request("set_scene", {"attach": [{
            "id": obj.id, "link": link, "size": list(obj.size),
            "pose": {"frame": link, "position": list(t_hand_obj.position), "orientation": list(t_hand_obj.orientation)},
        }]})
        self._attached[obj.id] = _Attached(side, obj, t_hand_obj)

    def detach(self, side: str) -> None:
        """Drops whatever is attached to ``side``'s hand from the scene (the world model puts it
        back as a world box at its place pose on the next sync)."""
        ids = [i for i, a in self._attached.items() if a.side == side]
        if not ids:
            return
        for i in ids:
            del self._attached[i]
        self.ensure_robot()
        self._request("set_scene", {"remove": ids})

    def holding(self) -> tuple[str, PerceivedObject, Pose] | None:
        """(side, object, T_hand_obj) of the object attached to a hand, or None."""
        for a in self._attached.values():
            return a.side, a.obj, a.t_hand_obj
        return None

    # -- plans -------------------------------------------------------------------------------

    def _speed(self) -> dict[str, float]:
        """Joint-space speed limits: gentler while a hand carries an object, so that it stays put."""
        if self._attached:
            return {"velocity_scaling": CARRY_VELOCITY_SCALING * self.speed_scaling,
                    "max_acceleration": CARRY_MAX_ACCELERATION}
        return {"velocity_scaling": self.speed_scaling, "max_acceleration": 3.0}

    def _state(self, joint_state: dict[str, float]) -> dict[str, float]:
        return {k: float(v) for k, v in joint_state.items() if k in self._variables}

    def _request(self, op: str, args: dict[str, Any], timeout: float = 30.0) -> dict[str, Any]:
        """One core request. A core that was restarted in between (so it has no robot) gets the
        robot, scene and attached objects again, and the request is sent once more."""
        try:
            return self.core.request(op, args, timeout=timeout)
        except CoreError as e:
            if e.code != "no_robot":
                raise
        self._generation = None
        self.ensure_robot()
        return self.core.request(op, args, timeout=timeout)

    def _call(self, op: str, args: dict[str, Any], timeout: float) -> dict[str, Any]:
        self.ensure_robot()
        try:
            return self._request(op, args, timeout=timeout)
        except CoreError as e:
            if e.code in PLANNING_CODES:
                raise PlanningFailed(e.code, e.message) from e
            raise

    def plan_to_pose(self, side: str, pose: Pose, start: dict[str, float], *, symmetric: bool = True,
                     timeout: float = 2.0) -> JointTrajectory:
        """A collision-free joint-space motion of ``side``'s hand to ``pose`` (world frame).

        Raises:
            PlanningFailed: unreachable, goal or start in collision, or timeout.
        """
        def plan() -> JointTrajectory:
            self.ensure_robot()
            goal: dict[str, Any] = {"pose": _pose(pose), "link": f"{side}_hand"}
            if symmetric:
                goal["yaw_offsets"] = [0.0, math.pi]
            result = self._call("plan", {"group": f"{side}_arm", "state": self._state(start), "goal": goal,
                                         "timeout": timeout, **self._speed()}, timeout + 10.0)
            return _trajectory(result["trajectory"])

        if self.observer is not None:
            return self.observer.plan_to_pose(side, pose, start, plan)
        return plan()

    def plan_to_joints(self, side: str, goal: dict[str, float], start: dict[str, float], *,
                       timeout: float = 2.0) -> JointTrajectory:
        """A collision-free motion of ``side``'s arm to joint positions."""
        self.ensure_robot()
        result = self._call("plan", {"group": f"{side}_arm", "state": self._state(start),
                                     "goal": {"joints": {k: float(v) for k, v in goal.items()}},
                                     "timeout": timeout, **self._speed()}, timeout + 10.0)
        return _trajectory(result["trajectory"])

    def plan_line(self, side: str, start: dict[str, float], waypoints: list[Pose], *,
                  collisions: bool = True) -> tuple[JointTrajectory, float]:
        """A straight-line tool path through ``waypoints``; returns (trajectory, fraction achieved)."""
        self.ensure_robot()
        result = self._call("plan_cartesian", {
            "group": f"{side}_arm", "state": self._state(start), "link": f"{side}_hand",
            "waypoints": [_pose(p) for p in waypoints], "avoid_collisions": collisions,
            "max_step": 0.005, "max_acceleration": 2.0, "velocity_scaling": 0.5 * self.speed_scaling,
        }, 30.0)
        return _trajectory(result["trajectory"]), float(result["fraction"])

    def tool_pose(self, side: str, state: dict[str, float]) -> Pose:
        """World pose of ``side``'s tool frame at ``state`` (forward kinematics in the core)."""
        link = f"{side}_hand"
        result = self._call("fk", {"state": self._state(state), "links": [link]}, 10.0)
        pose = result["poses"][link]
        return Pose(tuple(pose["position"]), tuple(pose["orientation"]))

    def blockers(self, side: str, pose: Pose, start: dict[str, float]) -> list[str]:
        """What ``side``'s arm would collide with with its hand at ``pose`` (for error messages):
        "table", object ids, or robot links. Empty when that cannot be told."""
        try:
            result = self.core.request("ik", {"group": f"{side}_arm", "pose": _pose(pose), "link": f"{side}_hand",
                                              "state": self._state(start), "check_collision": False,
                                              "timeout": 0.1}, timeout=10.0)
            state = dict(self._state(start))
            state.update(zip(result["joint_names"], result["positions"]))
            check = self.core.request("check_state", {"state": state}, timeout=10.0)
        except CoreError:
            return []
        pairs = sorted({f"{c['a']} / {c['b']}" for c in check["collisions"]})
        if self.observer is not None:
            self.observer.blockers(pairs)
        return pairs

    def ik(self, side: str, pose: Pose, start: dict[str, float], timeout: float = 0.2, *,
           check_collision: bool = True) -> dict[str, float]:
        """Joint positions putting ``side``'s hand at ``pose``. Raises PlanningFailed."""
        def solve() -> dict[str, float]:
            result = self._call("ik", {"group": f"{side}_arm", "pose": _pose(pose), "link": f"{side}_hand",
                                       "state": self._state(start), "timeout": timeout,
                                       "check_collision": check_collision}, timeout + 10.0)
            return dict(zip(result["joint_names"], result["positions"]))

        if self.observer is not None and check_collision:
            return self.observer.ik(side, pose, start, solve)
        return solve()


def _pose(p: Pose) -> dict[str, Any]:
    return {"frame": "world", "position": list(p.position), "orientation": list(p.orientation)}


def _points(points_id: str, points: np.ndarray, resolution: float) -> dict[str, Any]:
    return {"id": points_id, "shape": "points", "resolution": float(resolution),
            "points": [float(v) for v in np.asarray(points, dtype=float).reshape(-1)],
            "pose": {"frame": "world", "position": [0.0, 0.0, 0.0], "orientation": [0.0, 0.0, 0.0, 1.0]}}


def _box(box_id: str, size: tuple, position: tuple, orientation: tuple) -> dict[str, Any]:
    return {"id": box_id, "size": list(size),
            "pose": {"frame": "world", "position": list(position), "orientation": list(orientation)}}


def _table_box(world: WorldModel) -> tuple:
    """The table as a slab: the hull's bounding rectangle in its principal axes, top at the plane."""
    table = world.table
    assert table is not None
    pts = np.asarray(table.hull, dtype=float)
    xy = pts[:, :2]
    centre = xy.mean(axis=0)
    cov = np.cov((xy - centre).T) if len(xy) > 2 else np.eye(2)
    _, vecs = np.linalg.eigh(cov)
    major = vecs[:, 1]
    yaw = math.atan2(major[1], major[0])
    c, s = math.cos(yaw), math.sin(yaw)
    local = (xy - centre) @ np.array([[c, -s], [s, c]])
    lo, hi = local.min(axis=0), local.max(axis=0)
    mid = centre + np.array([[c, -s], [s, c]]) @ ((lo + hi) / 2)
    z = table.height - TABLE_THICKNESS / 2
    size = (float(hi[0] - lo[0]), float(hi[1] - lo[1]), TABLE_THICKNESS)
    return size, (float(mid[0]), float(mid[1]), float(z)), Pose.from_xyz_rpy(0, 0, 0, 0, 0, yaw).orientation


def _trajectory(raw: dict[str, Any]) -> JointTrajectory:
    return JointTrajectory(
        joint_names=tuple(raw["joint_names"]),
        positions=np.asarray(raw["positions"], dtype=float),
        times=np.asarray(raw["times"], dtype=float),
    )
