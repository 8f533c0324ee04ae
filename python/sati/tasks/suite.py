"""The seeded task suite: one goal per scene seed, of each goal kind in turn.

Goals are drawn from what is perceived (as an operator would state them) with a seeded random
generator. Only objects the engine can grasp where they stand are named by a goal: the suite
measures reaching goals the robot can reach (unreachable goals are tested apart).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from sati.tasks.goals import (
    COOL,
    WARM,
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
from sati.tasks.layout import Layout, Placed

#: Half side of a region an object is put into, and of a region to sort into (m).
REGION_HALF = 0.07
#: Where on the table the suite puts regions and targets: x range and |y| range (m), within
#: comfortable reach of both arms.
REACH_X = (0.45, 0.62)
REACH_Y = 0.25


def _rng_choice(rng: np.random.Generator, items: list[Placed], n: int) -> list[Placed]:
    picked = rng.choice(len(items), size=n, replace=False)
    return [items[int(i)] for i in picked]


def _compact(objects: list[Placed]) -> list[Placed]:
    """Objects that are neither sticks nor tall: they stack and line up well."""
    return [o for o in objects if max(o.size[:2]) < 2.5 * min(o.size[:2]) and o.size[2] <= 1.2 * max(o.size[:2])]


def _tower(layout: Layout, objs: list[Placed], rng: np.random.Generator) -> Goal:
    flat = sorted(_compact(objs), key=lambda o: -(o.size[0] * o.size[1]))
    base = flat[0]
    tops = [o for o in flat[1:] if o.size[0] * o.size[1] <= base.size[0] * base.size[1]]
    return Tower((base.id, _rng_choice(rng, tops, 1)[0].id))


def _put_in_region(layout: Layout, objs: list[Placed], rng: np.random.Generator) -> Goal:
    obj = _rng_choice(rng, _compact(objs), 1)[0]
    side = -1.0 if obj.y > 0 else 1.0  # across the table: a real carry
    x = float(rng.uniform(*REACH_X))
    y = side * float(rng.uniform(0.05, REACH_Y - REGION_HALF))
    return PutInRegion(obj.id, Region.around(x, y, REGION_HALF, "the marked square"))


def _clear_region(layout: Layout, objs: list[Placed], rng: np.random.Generator) -> Goal:
    obj = _rng_choice(rng, objs, 1)[0]
    half = max(obj.size[:2]) / 2 + 0.02
    return ClearRegion(Region.around(obj.x, obj.y, half, "the marked rectangle"))


def _line_up(layout: Layout, objs: list[Placed], rng: np.random.Generator) -> Goal:
    chosen = _rng_choice(rng, _compact(objs), 3)
    return LineUp(tuple(o.id for o in chosen), edge="near", inset=0.13, gap=0.04)


def _sort(layout: Layout, objs: list[Placed], rng: np.random.Generator) -> Goal:
    warm = [o for o in _compact(objs) if o.colour in WARM]
    cool = [o for o in _compact(objs) if o.colour in COOL]
    chosen = _rng_choice(rng, warm, 1) + _rng_choice(rng, cool, 1)
    rest = [o for o in warm + cool if o not in chosen]
    chosen += _rng_choice(rng, rest, min(1, len(rest)))
    x = float(rng.uniform(0.50, 0.56))
    regions = (Region(x - 0.09, 0.10, x + 0.09, 0.28, "the left tray"),
               Region(x - 0.09, -0.28, x + 0.09, -0.10, "the right tray"))
    return SortByColour(regions, (WARM, COOL), tuple(o.id for o in chosen))


def _target_poses(layout: Layout, objs: list[Placed], rng: np.random.Generator) -> Goal:
    chosen = _rng_choice(rng, _compact(objs), 2)
    poses = []
    for i, obj in enumerate(chosen):
        x = float(rng.uniform(*REACH_X))
        y = (1 if i == 0 else -1) * float(rng.uniform(0.02, REACH_Y - 0.05))
        poses.append(ObjectPose(obj.id, x, y, float(rng.uniform(-math.pi / 4, math.pi / 4))))
    return TargetPoses(tuple(poses))


#: Goal makers by kind, in the order the suite cycles through them.
MAKERS: dict[str, Callable[[Layout, list[Placed], np.random.Generator], Goal]] = {
    "tower": _tower, "put_in_region": _put_in_region, "clear_region": _clear_region, "line_up": _line_up,
    "sort_by_colour": _sort, "target_poses": _target_poses,
}


def make_goal(kind: str, layout: Layout, graspable: list[Placed], seed: int) -> Goal:
    """The suite's goal of ``kind`` for a perceived layout, naming only ``graspable`` objects.

    Raises:
        KeyError: unknown kind.
        ValueError: the scene has too few suitable objects for this kind of goal.
    """
    try:
        return MAKERS[kind](layout, graspable, np.random.default_rng(seed))
    except (ValueError, IndexError):
        raise ValueError(f"the scene has too few suitable objects for a {kind.replace('_', ' ')} goal") from None


def goal_for(kinds: list[str], first: int, layout: Layout, graspable: list[Placed], seed: int) -> Goal:
    """The goal of ``kinds[first]`` if the scene allows it, else of the next kind that it allows.

    Raises:
        ValueError: the scene allows none of the kinds.
    """
    for k in range(len(kinds)):
        try:
            return make_goal(kinds[(first + k) % len(kinds)], layout, graspable, seed)
        except ValueError:
            continue
    raise ValueError("the scene has too few suitable objects for any goal")


def graspable(session: Any, layout: Layout) -> list[Placed]:
    """The objects the engine can grasp where they stand now."""
    return [o for o in layout.objects.values() if session.feasibility("pick", id=o.id)[0]]
