"""Typed wrappers for the planning ops (numpy in and out) and the :class:`Trajectory` value.

The ops are documented in ``python/sati/protocol/ops/planning.json`` and ``docs/planning.md``.
Poses are a position (m) and a quaternion (x, y, z, w) in ``frame`` (``"world"`` = the robot's
root link, or a link name).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

_IDENTITY = (0.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Timed joint waypoints of a planning group.

    Consecutive waypoints are joined by straight joint-space segments (the motion the core
    collision-checked), so :meth:`at` (linear interpolation) reproduces the checked path.

    Attributes:
        joint_names: the J joint names, the columns of ``positions``.
        positions: (N, J) joint positions, rad or m.
        times: (N,) increasing timestamps from the start, s; ``times[0] == 0``.
    """

    joint_names: tuple[str, ...]
    positions: np.ndarray = field(repr=False)
    times: np.ndarray = field(repr=False)

    def __post_init__(self) -> None:
        positions = np.array(self.positions, dtype=float, ndmin=2)
        times = np.array(self.times, dtype=float).reshape(-1)
        if positions.shape != (len(times), len(self.joint_names)):
            raise ValueError(
                f"positions must have shape (len(times), len(joint_names)) = "
                f"({len(times)}, {len(self.joint_names)}), got {positions.shape}"
            )
        if len(times) == 0:
            raise ValueError("a trajectory needs at least one waypoint")
        if np.any(np.diff(times) < 0):
            raise ValueError("times must not decrease")
        positions.setflags(write=False)
        times.setflags(write=False)
        object.__setattr__(self, "joint_names", tuple(self.joint_names))
        object.__setattr__(self, "positions", positions)
        object.__setattr__(self, "times", times)

    @classmethod
    def from_wire(cls, data: Mapping[str, Any]) -> Trajectory:
        """Builds a trajectory from the ``trajectory`` map of a plan reply."""
        names = tuple(data["joint_names"])
        positions = np.asarray(data["positions"], dtype=float).reshape(-1, len(names))
        return cls(names, positions, np.asarray(data["times"], dtype=float))

    @property
    def duration(self) -> float:
        """Time of the last waypoint, s."""
        return float(self.times[-1])

    def __len__(self) -> int:
        return len(self.times)

    def at(self, t: float | ArrayLike) -> np.ndarray:
        """Joint positions at time(s) t (s, clamped to [0, duration]), linear between waypoints.

        Returns:
            (J,) for a scalar t, (M, J) for M times.
        """
        ts = np.asarray(t, dtype=float)
        flat = np.atleast_1d(ts)
        out = np.stack([np.interp(flat, self.times, self.positions[:, j])
                        for j in range(self.positions.shape[1])], axis=-1)
        return out[0] if ts.ndim == 0 else out

    def resample(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Samples every dt seconds (the end included).

        Returns:
            (times (M,), positions (M, J)).

        Raises:
            ValueError: dt is not positive.
        """
        if not dt > 0:
            raise ValueError(f"dt must be > 0, got {dt}")
        times = np.append(np.arange(0.0, self.duration, dt), self.duration)
        return times, self.at(times)

    def densify(self, max_step: float) -> np.ndarray:
        """Waypoints with extra states inserted so that consecutive ones are at most max_step
        apart in joint space (rad); for checking the path state by state."""
        if not max_step > 0:
            raise ValueError(f"max_step must be > 0, got {max_step}")
        out = [self.positions[:1]]
        for a, b in zip(self.positions[:-1], self.positions[1:]):
            n = max(1, int(np.ceil(np.linalg.norm(b - a) / max_step)))
            f = np.arange(1, n + 1)[:, None] / n
            out.append(a + f * (b - a))
        return np.concatenate(out)


@dataclass(frozen=True, eq=False)
class PlanResult:
    """Reply of :meth:`PlanningApi.plan`.

    Attributes:
        trajectory: the timed trajectory.
        path: (K, J) vertices of the geometric path.
        planning_time: s, measured in the core.
        path_length: joint-space length of path, rad.
        method: ``"direct"`` or ``"rrtconnect"``.
        goal_candidates: goal states offered to the planner.
        clearance_applied: the path keeps the scene's padding at its checked states (it is
            free under the exact shapes either way).
        blend_deviation: largest joint-space deviation from ``path`` allowed at a corner the
            trajectory passes at speed, rad (0 when it blends none).
        corner_stops: interior vertices of ``path`` where the trajectory comes to rest.
        mended_edges: edges of the search's path that slipped past an obstacle between their
            checked states and were replaced by two through a free middle state.
    """

    trajectory: Trajectory
    path: np.ndarray = field(repr=False)
    planning_time: float
    path_length: float
    method: str
    goal_candidates: int
    clearance_applied: bool = False
    blend_deviation: float = 0.0
    corner_stops: int = 0
    mended_edges: int = 0


@dataclass(frozen=True, eq=False)
class CartesianResult:
    """Reply of :meth:`PlanningApi.plan_cartesian`.

    Attributes:
        trajectory: the timed trajectory of the achieved part.
        fraction: share of the path achieved, 0..1.
        max_deviation: largest tool distance from the straight lines, m (the trajectory's
            waypoints included).
        planning_time: s, measured in the core.
        blend_deviation: largest joint-space deviation allowed at a blended corner, rad.
        corner_stops: interior path vertices where the trajectory comes to rest.
    """

    trajectory: Trajectory
    fraction: float
    max_deviation: float
    planning_time: float
    blend_deviation: float = 0.0
    corner_stops: int = 0


@dataclass(frozen=True, eq=False)
class TimingResult:
    """Reply of :meth:`PlanningApi.time_path`.

    Attributes:
        trajectory: the timed trajectory.
        blend_deviation: largest joint-space deviation allowed at a blended corner, rad.
        corner_stops: interior path vertices where the trajectory comes to rest.
        time_seconds: s the core spent on the request.
    """

    trajectory: Trajectory
    blend_deviation: float
    corner_stops: int
    time_seconds: float


def _vec(value: ArrayLike, n: int, name: str) -> list[float]:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.shape != (n,):
        raise ValueError(f"{name} must have {n} numbers, got shape {np.shape(value)}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr.tolist()


def _pose(position: ArrayLike, orientation: ArrayLike | None, frame: str, name: str) -> dict[str, Any]:
    return {
        "frame": frame,
        "position": _vec(position, 3, f"{name} position"),
        "orientation": _vec(_IDENTITY if orientation is None else orientation, 4, f"{name} orientation"),
    }


def _state(state: Mapping[str, float] | None) -> dict[str, float] | None:
    return None if state is None else {str(k): float(v) for k, v in state.items()}


def _put(args: dict[str, Any], **options: Any) -> dict[str, Any]:
    args.update({k: v for k, v in options.items() if v is not None})
    return args


def _box(obj: Mapping[str, Any], name: str) -> dict[str, Any]:
    out: dict[str, Any] = {"id": str(obj["id"])}
    if "shape" in obj:
        out["shape"] = str(obj["shape"])
    if "size" in obj:
        out["size"] = _vec(obj["size"], 3, f"{name} size")
    for key in ("radius", "length", "resolution"):
        if key in obj:
            out[key] = float(obj[key])
    if "points" in obj:
        out["points"] = np.asarray(obj["points"], dtype=float).reshape(-1).tolist()
        obj = {"position": (0.0, 0.0, 0.0), **obj}  # points are in the world frame by default
    if "vertices" in obj:
        out["vertices"] = np.asarray(obj["vertices"], dtype=float).reshape(-1).tolist()
    if "triangles" in obj:
        out["triangles"] = [int(i) for i in np.asarray(obj["triangles"]).reshape(-1)]
    if "file" in obj:
        out["file"] = str(obj["file"])
    if "scale" in obj:
        out["scale"] = _vec(obj["scale"], 3, f"{name} scale")
    if "position" in obj:
        out["pose"] = _pose(obj["position"], obj.get("orientation"), obj.get("frame", "world"), name)
    return out


class PlanningApi:
    """Mixin of :class:`sati.core.Core` for the planning ops."""

    # request() comes from sati.core.client.Transport, which every Core class also inherits.
    request: Any

    def load_robot(
        self,
        urdf: str,
        *,
        srdf: str | None = None,
        collision_shape: str | None = None,
        matrix_samples: int | None = None,
        use_cache: bool | None = None,
        timeout: float = 300.0,
    ) -> dict[str, Any]:
        """Loads a URDF and its SRDF (default: the URDF's path with ``.srdf``).

        Args:
            urdf: path of the URDF on the core's machine.
            collision_shape: ``"convex"`` (default) or ``"mesh"``.
            matrix_samples: random states for the disabled-pair matrix (default 10000).
            use_cache: read / write the matrix cache beside the URDF (default true).
            timeout: request time limit, s (computing the matrix takes a few seconds).

        Returns:
            name, root_link, links, joints, groups, named_states, state, disabled_pairs, ...

        Raises:
            CoreError: ``robot_load_failed`` naming the file at fault.
        """
        args = _put({"urdf": str(urdf)}, srdf=None if srdf is None else str(srdf),
                    collision_shape=collision_shape, matrix_samples=matrix_samples, use_cache=use_cache)
        return self.request("load_robot", args, timeout=timeout)

    def set_state(self, state: Mapping[str, float] | None = None, *,
                  named_state: str | None = None) -> dict[str, float]:
        """Sets (joint name -> position) the core's current state, after ``named_state``.

        Returns:
            the full current state.
        """
        args = _put({}, state=_state(state), named_state=named_state)
        return self.request("set_state", args)["state"]

    def set_scene(
        self,
        *,
        objects: Iterable[Mapping[str, Any]] | None = None,
        remove: Iterable[str] | None = None,
        attach: Iterable[Mapping[str, Any]] | None = None,
        detach: Iterable[str] | None = None,
        clear: bool = False,
        padding: float | None = None,
    ) -> dict[str, Any]:
        """Updates the collision scene incrementally (clear, padding, remove, objects, attach,
        detach, in that order).

        Args:
            objects: world shapes ``{"id", ["shape"], "size" (3,) | "radius" [+ "length"],
                "position" (3,), "orientation" (4,), "frame"}`` to add, or to move when the id
                exists; shape is ``"box"`` (default), ``"cylinder"``, ``"sphere"`` or
                ``"capsule"`` (axis along the local z), ``"points"`` (``"points"`` (N, 3) in
                the world frame unless a pose is given, ``"resolution"``: an occupancy
                obstacle for clutter perception did not segment), ``"convex_mesh"`` (the hull
                of ``"vertices"`` (N, 3)) or ``"mesh"`` (``"vertices"`` and ``"triangles"``
                (M, 3) vertex indices, concave allowed); either mesh may instead name a
                ``"file"`` the core reads, with ``"scale"`` (3,).
            remove: ids to remove.
            attach: ``{"id", "link", [shape fields as in objects, "position",
                "orientation", "frame"], ["touch_links"]}`` (any shape but points); without
                a shape or size the world object of that id is attached where it is.
            detach: attached ids turned back into world boxes.
            clear: remove everything first.
            padding: clearance, m: steers the planner, never refuses an exactly-free state.

        Returns:
            objects (ids), attached (ids), padding.
        """
        args: dict[str, Any] = {}
        if clear:
            args["clear"] = True
        if padding is not None:
            args["padding"] = float(padding)
        if remove is not None:
            args["remove"] = [str(i) for i in remove]
        if objects is not None:
            args["objects"] = [_box(o, f"objects[{i}]") for i, o in enumerate(objects)]
        if attach is not None:
            items = []
            for i, a in enumerate(attach):
                item = _box(a, f"attach[{i}]")
                item["link"] = str(a["link"])
                if "touch_links" in a:
                    item["touch_links"] = [str(x) for x in a["touch_links"]]
                items.append(item)
            args["attach"] = items
        if detach is not None:
            args["detach"] = [str(i) for i in detach]
        return self.request("set_scene", args)

    def ik(
        self,
        group: str,
        position: ArrayLike,
        orientation: ArrayLike | None = None,
        *,
        frame: str = "world",
        link: str | None = None,
        state: Mapping[str, float] | None = None,
        timeout: float | None = None,
        check_collision: bool | None = None,
    ) -> dict[str, Any]:
        """Joint positions that put the group's tool link at the pose.

        Returns:
            joint_names, positions (np.ndarray), position_error (m), orientation_error (rad),
            attempts, seconds.

        Raises:
            CoreError: ``unreachable`` (with the distance and the reach), ``goal_in_collision``.
        """
        args = _put({"group": group, "pose": _pose(position, orientation, frame, "pose")},
                    link=link, state=_state(state), timeout=timeout, check_collision=check_collision)
        reply = self.request("ik", args, timeout=(timeout or 0.05) + 30.0)
        reply["positions"] = np.asarray(reply["positions"], dtype=float)
        return reply

    def plan(
        self,
        group: str,
        *,
        goal_positions: ArrayLike | None = None,
        goal_joints: Mapping[str, float] | None = None,
        goal_named_state: str | None = None,
        goal_position: ArrayLike | None = None,
        goal_orientation: ArrayLike | None = None,
        frame: str = "world",
        link: str | None = None,
        yaw_offsets: Sequence[float] | None = None,
        state: Mapping[str, float] | None = None,
        timeout: float | None = None,
        motion_resolution: float | None = None,
        range: float | None = None,
        goal_candidates: int | None = None,
        simplify: bool | None = None,
        direct: bool | None = None,
        velocity_scaling: float | None = None,
        max_acceleration: float | None = None,
        joint_accelerations: Mapping[str, float] | None = None,
        max_deviation: float | None = None,
        sample_dt: float | None = None,
        seed: int | None = None,
        use_clearance: bool | None = None,
        clearance_checks: int | None = None,
    ) -> PlanResult:
        """Plans a collision-free trajectory to exactly one goal: ``goal_positions`` (the group's
        joints), ``goal_joints`` (name -> position), ``goal_named_state`` or a tool pose
        (``goal_position`` + ``goal_orientation`` in ``frame``, optionally any of
        ``yaw_offsets`` about the tool z axis). ``seed`` makes the plan repeatable;
        ``use_clearance=False`` plans on the exact shapes only (the scene's padding ignored);
        ``clearance_checks`` bounds the motion checks of the search with the padding.
        The trajectory is time-optimal under the URDF velocity limits (× ``velocity_scaling``)
        and ``max_acceleration`` (rad/s², per joint by ``joint_accelerations``), passing
        corners on collision-checked blends within ``max_deviation`` (rad) of the path.

        Raises:
            ValueError: not exactly one goal.
            CoreError: ``start_in_collision``, ``goal_in_collision``, ``unreachable``,
                ``timeout``.
        """
        goal: dict[str, Any] = {}
        if goal_positions is not None:
            goal["positions"] = np.asarray(goal_positions, dtype=float).reshape(-1).tolist()
        if goal_joints is not None:
            goal["joints"] = _state(goal_joints)
        if goal_named_state is not None:
            goal["named_state"] = goal_named_state
        if goal_position is not None:
            goal["pose"] = _pose(goal_position, goal_orientation, frame, "goal")
            _put(goal, link=link, yaw_offsets=None if yaw_offsets is None else [float(y) for y in yaw_offsets])
        if len([k for k in goal if k in ("positions", "joints", "named_state", "pose")]) != 1:
            raise ValueError("give exactly one of goal_positions, goal_joints, goal_named_state or goal_position")
        args = _put({"group": group, "goal": goal}, state=_state(state), timeout=timeout,
                    motion_resolution=motion_resolution, range=range, goal_candidates=goal_candidates,
                    simplify=simplify, direct=direct, velocity_scaling=velocity_scaling,
                    max_acceleration=max_acceleration, sample_dt=sample_dt, seed=seed,
                    use_clearance=use_clearance, clearance_checks=clearance_checks,
                    max_deviation=max_deviation,
                    joint_accelerations=_state(joint_accelerations))
        reply = self.request("plan", args, timeout=(timeout or 1.0) + 30.0)
        return PlanResult(
            trajectory=Trajectory.from_wire(reply["trajectory"]),
            path=np.asarray(reply["path"], dtype=float),
            planning_time=float(reply["planning_time"]),
            path_length=float(reply["path_length"]),
            method=str(reply["method"]),
            goal_candidates=int(reply["goal_candidates"]),
            clearance_applied=bool(reply.get("clearance_applied", False)),
            blend_deviation=float(reply.get("blend_deviation", 0.0)),
            corner_stops=int(reply.get("corner_stops", 0)),
            mended_edges=int(reply.get("mended_edges", 0)),
        )

    def plan_cartesian(
        self,
        group: str,
        waypoints: Iterable[tuple[ArrayLike, ArrayLike]],
        *,
        frame: str = "world",
        link: str | None = None,
        state: Mapping[str, float] | None = None,
        max_step: float | None = None,
        max_rotation_step: float | None = None,
        jump_threshold: float | None = None,
        max_joint_jump: float | None = None,
        avoid_collisions: bool | None = None,
        motion_resolution: float | None = None,
        velocity_scaling: float | None = None,
        max_acceleration: float | None = None,
        joint_accelerations: Mapping[str, float] | None = None,
        max_deviation: float | None = None,
        sample_dt: float | None = None,
    ) -> CartesianResult:
        """A straight-line tool path through ``waypoints`` ((position, orientation) pairs in
        ``frame``), like MoveIt's computeCartesianPath; see ``fraction`` for how far it got.

        Raises:
            CoreError: ``start_in_collision``.
        """
        wps = [_pose(p, o, frame, f"waypoints[{i}]") for i, (p, o) in enumerate(waypoints)]
        args = _put({"group": group, "waypoints": wps}, link=link, state=_state(state),
                    max_step=max_step, max_rotation_step=max_rotation_step,
                    jump_threshold=jump_threshold, max_joint_jump=max_joint_jump,
                    avoid_collisions=avoid_collisions, motion_resolution=motion_resolution,
                    velocity_scaling=velocity_scaling, max_acceleration=max_acceleration,
                    sample_dt=sample_dt, max_deviation=max_deviation,
                    joint_accelerations=_state(joint_accelerations))
        reply = self.request("plan_cartesian", args)
        return CartesianResult(
            trajectory=Trajectory.from_wire(reply["trajectory"]),
            fraction=float(reply["fraction"]),
            max_deviation=float(reply["max_deviation"]),
            planning_time=float(reply["planning_time"]),
            blend_deviation=float(reply.get("blend_deviation", 0.0)),
            corner_stops=int(reply.get("corner_stops", 0)),
        )

    def time_path(
        self,
        group: str,
        path: ArrayLike,
        *,
        state: Mapping[str, float] | None = None,
        check_collisions: bool | None = None,
        motion_resolution: float | None = None,
        velocity_scaling: float | None = None,
        max_acceleration: float | None = None,
        joint_accelerations: Mapping[str, float] | None = None,
        max_deviation: float | None = None,
        sample_dt: float | None = None,
    ) -> TimingResult:
        """Times a (K, J) joint path of ``group`` as :meth:`plan` times its paths: time-optimal
        under the URDF velocity limits and the acceleration limits, corners passed on blends
        within ``max_deviation`` (rad), each checked against the scene unless
        ``check_collisions`` is false.

        Raises:
            ValueError: path is not a non-empty finite (K, J) array.
            CoreError: ``invalid_argument`` (rows of the wrong length, bad limits).
        """
        rows = np.asarray(path, dtype=float)
        if rows.ndim != 2 or len(rows) == 0 or not np.all(np.isfinite(rows)):
            raise ValueError(f"path must be a non-empty finite (K, J) array, got shape {rows.shape}")
        args = _put({"group": group, "path": rows.tolist()}, state=_state(state),
                    check_collisions=check_collisions, motion_resolution=motion_resolution,
                    velocity_scaling=velocity_scaling, max_acceleration=max_acceleration,
                    joint_accelerations=_state(joint_accelerations), max_deviation=max_deviation,
                    sample_dt=sample_dt)
        reply = self.request("time_path", args)
        return TimingResult(
            trajectory=Trajectory.from_wire(reply["trajectory"]),
            blend_deviation=float(reply["blend_deviation"]),
            corner_stops=int(reply["corner_stops"]),
            time_seconds=float(reply["time_seconds"]),
        )

    def check_state(self, state: Mapping[str, float] | None = None, *,
                    group: str | None = None) -> dict[str, Any]:
        """Whether a state is within limits and collision-free.

        Returns:
            valid, within_limits, collisions (list of {"a", "b"} names).
        """
        return self.request("check_state", _put({}, state=_state(state), group=group))

    def fk(self, state: Mapping[str, float] | None = None, *,
           links: Iterable[str] | None = None) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """World poses of links (default: every group's tip) at a state.

        Returns:
            link name -> (position (3,), quaternion (x, y, z, w) (4,)).
        """
        args = _put({}, state=_state(state), links=None if links is None else [str(x) for x in links])
        poses = self.request("fk", args)["poses"]
        return {name: (np.asarray(p["position"], dtype=float), np.asarray(p["orientation"], dtype=float))
                for name, p in poses.items()}


__all__ = ["CartesianResult", "PlanResult", "PlanningApi", "TimingResult", "Trajectory"]
