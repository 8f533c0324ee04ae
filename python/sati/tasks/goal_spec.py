"""Goals as plain JSON-able maps (the GUI and scripts state goals this way), both directions.

Formats (world frame, metres, radians; a region is ``[x_min, y_min, x_max, y_max]``)::

    {"kind": "tower", "ids": ["obj-3", "obj-4"]}                    # obj-4 on obj-3
    {"kind": "put_in_region", "object_id": "obj-2", "region": [0.45, 0.1, 0.6, 0.25]}
    {"kind": "clear_region", "region": [0.45, -0.1, 0.6, 0.1]}
    {"kind": "line_up", "ids": ["obj-1", "obj-2"], "edge": "near"}
    {"kind": "sort_by_colour", "regions": [[...], [...]], "ids": ["obj-1", "obj-5"]}   # ids optional
    {"kind": "target_poses", "poses": [{"id": "obj-2", "x": 0.5, "y": 0.1, "yaw": 0.0}]}
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from sati.tasks.goals import (
    GOAL_KINDS,
    ClearRegion,
    Goal,
    LineUp,
    ObjectPose,
    PutInRegion,
    Region,
    SortByColour,
    TargetPoses,
    Tower,
)

#: Most objects a goal may name (a longer list is refused, not truncated).
MAX_IDS = 16


def _field(spec: dict[str, Any], name: str) -> Any:
    if name not in spec:
        raise ValueError(f"the {spec.get('kind', 'goal')} goal needs {name!r}")
    return spec[name]


def _ids(value: Any, what: str) -> tuple[str, ...]:
    if not isinstance(value, Sequence) or isinstance(value, str) or len(value) > MAX_IDS:
        raise ValueError(f"{what} must be a list of at most {MAX_IDS} object ids")
    if not all(isinstance(v, str) and 0 < len(v) <= 40 for v in value):
        raise ValueError(f"{what} must hold object ids (short strings)")
    return tuple(value)


def _region(value: Any, name: str) -> Region:
    numbers = isinstance(value, Sequence) and not isinstance(value, str) and len(value) == 4 and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    if not numbers:
        raise ValueError(f"{name} must be [x_min, y_min, x_max, y_max] in metres")
    x0, y0, x1, y1 = value
    return Region(min(x0, x1), min(y0, y1), max(x0, x1), max(y0, y1), name)


def _pose(value: Any) -> ObjectPose:
    if not isinstance(value, dict) or not isinstance(value.get("id"), str):
        raise ValueError("each target pose needs an object 'id' and 'x', 'y' (and 'yaw')")  # noqa: TRY004 -- bad input, not a bug
    try:
        return ObjectPose(value["id"], value["x"], value["y"], value.get("yaw", 0.0))
    except KeyError as e:
        raise ValueError(f"the target pose of {value['id']} needs {e.args[0]!r}") from None


def goal_from_spec(spec: Any) -> Goal:
    """The goal a map describes.

    Raises:
        ValueError: not a map, an unknown kind, or a missing / malformed field (the message
            says which, in plain words).
    """
    if not isinstance(spec, dict):
        raise ValueError("a goal must be a map with a 'kind'")  # noqa: TRY004 -- bad input, not a bug
    kind = spec.get("kind")
    if kind not in GOAL_KINDS:
        raise ValueError(f"unknown goal kind {str(kind)[:40]!r}; one of {', '.join(GOAL_KINDS)}")
    if kind == "tower":
        return Tower(_ids(_field(spec, "ids"), "the tower"))
    if kind == "put_in_region":
        object_id = _field(spec, "object_id")
        return PutInRegion(_ids([object_id], "the object")[0], _region(_field(spec, "region"), "the region"))
    if kind == "clear_region":
        return ClearRegion(_region(_field(spec, "region"), "the region to clear"))
    if kind == "line_up":
        return LineUp(_ids(_field(spec, "ids"), "the line"), edge=str(spec.get("edge", "near")))
    if kind == "sort_by_colour":
        regions = _field(spec, "regions")
        if not isinstance(regions, Sequence) or len(regions) != 2:
            raise ValueError("sorting needs two regions")
        ids = spec.get("ids")
        return SortByColour((_region(regions[0], "the first region"), _region(regions[1], "the second region")),
                            ids=None if ids is None else _ids(ids, "the objects to sort"))
    poses = _field(spec, "poses")
    if not isinstance(poses, Sequence) or isinstance(poses, str) or not 0 < len(poses) <= MAX_IDS:
        raise ValueError(f"target poses must be a list of 1 to {MAX_IDS} poses")
    return TargetPoses(tuple(_pose(p) for p in poses))


def _region_list(r: Region) -> list[float]:
    return [r.x_min, r.y_min, r.x_max, r.y_max]


def goal_to_spec(goal: Goal) -> dict[str, Any]:
    """The map that describes ``goal`` (``goal_from_spec`` reads it back)."""
    if isinstance(goal, Tower):
        return {"kind": goal.kind, "ids": list(goal.ids)}
    if isinstance(goal, PutInRegion):
        return {"kind": goal.kind, "object_id": goal.object_id, "region": _region_list(goal.region)}
    if isinstance(goal, ClearRegion):
        return {"kind": goal.kind, "region": _region_list(goal.region)}
    if isinstance(goal, LineUp):
        return {"kind": goal.kind, "ids": list(goal.ids), "edge": goal.edge}
    if isinstance(goal, SortByColour):
        spec: dict[str, Any] = {"kind": goal.kind, "regions": [_region_list(r) for r in goal.regions]}
        return spec if goal.ids is None else {**spec, "ids": list(goal.ids)}
    return {"kind": goal.kind, "poses": [{"id": p.object_id, "x": p.x, "y": p.y, "yaw": p.yaw} for p in goal.poses]}
