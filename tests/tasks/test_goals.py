"""Goals as values: refused when malformed, and judged on layouts built here (no simulation)."""

from __future__ import annotations

import math

import pytest

from sati.engine.world_model import Table
from sati.tasks import (
    ClearRegion,
    Layout,
    LineUp,
    ObjectPose,
    Placed,
    PutInRegion,
    Region,
    SortByColour,
    TargetPoses,
    Tower,
    stack,
)
from sati.tasks.spots import SpotParams, free_spots
from sati.tasks.truth import as_perceived

TABLE = Table(normal=(0.0, 0.0, 1.0), centroid=(0.625, 0.0, 0.75),
              hull=((0.35, -0.5, 0.75), (0.9, -0.5, 0.75), (0.9, 0.5, 0.75), (0.35, 0.5, 0.75)),
              coefficients=(0.0, 0.0, 1.0, -0.75))


def box(object_id: str, x: float, y: float, *, z: float | None = None, size: float = 0.05,
        colour: str = "red", yaw: float = 0.0) -> Placed:
    return Placed(object_id, f"{colour} box", x, y, 0.75 + size / 2 if z is None else z, yaw,
                  (size, size, size), colour)


def layout(*objects: Placed) -> Layout:
    return Layout({o.id: o for o in objects}, TABLE)


def test_malformed_goals_are_refused_with_a_reason() -> None:
    with pytest.raises(ValueError, match="at least 2"):
        Tower(("a",))
    with pytest.raises(ValueError, match="twice"):
        Tower(("a", "a"))
    with pytest.raises(ValueError, match="finite"):
        Region(0.4, math.nan, 0.5, 0.1)
    with pytest.raises(ValueError, match="2 cm"):
        Region(0.4, 0.0, 0.41, 0.1)
    with pytest.raises(ValueError, match="unknown edge"):
        LineUp(("a", "b"), edge="top")
    with pytest.raises(ValueError, match="both groups"):
        SortByColour((Region(0.4, 0.1, 0.6, 0.3), Region(0.4, -0.3, 0.6, -0.1)), (("red",), ("red", "blue")))
    with pytest.raises(ValueError, match="finite"):
        ObjectPose("a", 0.5, math.inf)


def test_goals_are_frozen_values() -> None:
    goal = stack("a", "b")
    assert goal == Tower(("b", "a")) and hash(goal) == hash(Tower(("b", "a")))
    with pytest.raises(AttributeError):
        goal.ids = ("c", "d")  # type: ignore[misc]


def test_a_tower_holds_only_when_each_level_rests_on_the_one_below() -> None:
    base = box("b", 0.5, 0.1)
    top_on = box("a", 0.505, 0.1, z=base.top + 0.025)
    assert stack("a", "b").satisfied(layout(base, top_on))
    beside = box("a", 0.6, 0.1)
    assert not stack("a", "b").satisfied(layout(base, beside))
    off_centre = box("a", 0.545, 0.1, z=base.top + 0.025)  # 4.5 cm off: resting, not centred
    assert not stack("a", "b").satisfied(layout(base, off_centre))


def test_region_goals_judge_footprints() -> None:
    region = Region(0.45, 0.0, 0.6, 0.15)
    inside, straddling = box("a", 0.52, 0.07), box("b", 0.44, 0.07)  # b: centre outside, one edge in
    assert PutInRegion("a", region).satisfied(layout(inside, straddling))
    assert not PutInRegion("b", region).satisfied(layout(inside, straddling))
    assert not ClearRegion(region).satisfied(layout(inside))
    assert ClearRegion(region).satisfied(layout(box("a", 0.52, -0.2), box("b", 0.7, 0.3)))
    assert [r.object_id for r in ClearRegion(region).unmet(layout(inside, straddling, box("c", 0.8, -0.3)))] == ["a", "b"]


def test_line_up_places_the_row_along_the_edge_in_order() -> None:
    objs = layout(box("a", 0.6, 0.2), box("b", 0.6, -0.2), box("c", 0.7, 0.0))
    targets = LineUp(("a", "b", "c"), edge="near", inset=0.12, gap=0.03).requirements(objs)
    assert [t.x for t in targets] == pytest.approx([0.47] * 3)
    ys = [t.y for t in targets]
    assert ys == sorted(ys) and ys[1] - ys[0] == pytest.approx(0.08) and sum(ys) == pytest.approx(0.0)
    done = layout(*(box(t.object_id, t.x + 0.01, t.y) for t in targets))
    assert LineUp(("a", "b", "c"), edge="near", inset=0.12, gap=0.03).satisfied(done)


def test_the_judge_describes_a_box_as_perception_does_whichever_axis_the_body_calls_x() -> None:
    # a 10 x 4 cm box whose body calls its short side x, turned a quarter and a bit: perception
    # calls the long side x, so the same box is (0.10, 0.04) turned by the bit only
    size, yaw = as_perceived((0.04, 0.10, 0.05), math.pi / 2 + 0.05)
    assert size == (0.10, 0.04, 0.05) and yaw == pytest.approx(0.05)
    assert as_perceived((0.10, 0.04, 0.05), 3.0)[1] == pytest.approx(3.0 - math.pi)  # yaw in [-pi/2, pi/2)
    as_body = Placed("a", "red box", 0.6, 0.0, 0.775, math.pi / 2 + 0.05, (0.04, 0.10, 0.05), "red")
    seen = Placed("a", "red box", 0.6, 0.0, 0.775, yaw, size, "red")
    assert all(min(math.dist(c, d) for d in as_body.footprint()) < 1e-9 for c in seen.footprint()), "not the same box"
    # a line along the near edge reads the box's length along the edge (4 cm) from the truth as
    # from perception: the row is the same
    others = (box("b", 0.6, 0.2), box("c", 0.7, -0.2))
    line = LineUp(("b", "a", "c"), edge="near", gap=0.03)
    assert [t.y for t in line.requirements(layout(seen, *others))] == pytest.approx([-0.075, 0.0, 0.075], abs=1e-3)


def test_sort_by_colour_and_target_poses() -> None:
    warm, cool = Region(0.45, 0.1, 0.6, 0.3, "warm"), Region(0.45, -0.3, 0.6, -0.1, "cool")
    goal = SortByColour((warm, cool))
    sorted_ = layout(box("r", 0.5, 0.2, colour="red"), box("g", 0.5, -0.2, colour="green"))
    assert goal.satisfied(sorted_)
    assert not goal.satisfied(layout(box("r", 0.5, -0.2, colour="red"), box("g", 0.5, 0.2, colour="green")))
    poses = TargetPoses((ObjectPose("r", 0.5, 0.2), ObjectPose("g", 0.7, 0.0)))
    assert [r.object_id for r in poses.unmet(sorted_)] == ["g"]
    with pytest.raises(KeyError, match="no object 'x'"):
        TargetPoses((ObjectPose("x", 0.5, 0.2),)).satisfied(sorted_)


def test_free_spots_keep_clear_of_objects_regions_and_the_edge() -> None:
    mover, other = box("a", 0.5, 0.0), box("b", 0.6, 0.0, size=0.08)
    keep = Region(0.35, -0.5, 0.55, 0.5)  # the whole near half
    spots = free_spots(layout(mover, other), mover, params=SpotParams(), keep_clear=[keep.polygon()])
    assert spots, "the far half of the table has room"
    for x, y in spots:
        assert x - 0.025 > 0.55 + 0.02, "a spot inside the kept-clear region"
        assert math.dist((x, y), (0.6, 0.0)) > 0.05, "a spot on the other object"
        assert 0.35 + 0.04 < x < 0.9 - 0.04 and -0.5 + 0.04 < y < 0.5 - 0.04, "a spot at the table edge"


def test_goal_specs_round_trip_and_bad_specs_say_what_is_wrong() -> None:
    from sati.tasks.goal_spec import goal_from_spec, goal_to_spec

    goals = [Tower(("a", "b", "c")), PutInRegion("a", Region(0.4, 0.0, 0.5, 0.1, "the region")),
             ClearRegion(Region(0.4, 0.0, 0.5, 0.1, "the region to clear")), LineUp(("a", "b"), edge="left"),
             SortByColour((Region(0.4, 0.1, 0.6, 0.3, "the first region"), Region(0.4, -0.3, 0.6, -0.1, "the second region")),
                          ids=("a", "b")),
             TargetPoses((ObjectPose("a", 0.5, 0.1, 0.3), ObjectPose("b", 0.6, -0.1)))]
    for goal in goals:
        assert goal_from_spec(goal_to_spec(goal)) == goal
    for spec, message in [([], "a map"), ({"kind": "fly"}, "unknown goal kind"), ({"kind": "tower"}, "needs 'ids'"),
                          ({"kind": "tower", "ids": "ab"}, "list"), ({"kind": "clear_region", "region": [0, 0, "x", 1]}, "x_min, y_min, x_max, y_max"),
                          ({"kind": "target_poses", "poses": [{"id": "a", "x": 0.5}]}, "needs 'y'"),
                          ({"kind": "put_in_region", "object_id": "a", "region": [0.4, 0.1, 0.4, 0.5]}, "2 cm")]:
        with pytest.raises(ValueError, match=message):
            goal_from_spec(spec)


def test_objects_perception_renumbered_are_found_again_and_the_goal_follows() -> None:
    from sati.tasks.identity import reidentify, renamed

    seen = layout(box("obj-1", 0.5, 0.1), box("obj-2", 0.6, -0.1, colour="blue"), box("obj-3", 0.7, 0.2))
    now = layout(box("obj-11", 0.505, 0.1), box("obj-12", 0.6, -0.09, colour="blue"),
                 box("obj-13", 0.78, 0.2), box("obj-14", 0.5, 0.3, colour="green"))
    mapping = reidentify(seen, now)
    assert mapping == {"obj-1": "obj-11", "obj-2": "obj-12"}, "obj-3 moved 8 cm: not the same object for sure"
    assert renamed(stack("obj-1", "obj-2"), mapping) == stack("obj-11", "obj-12")
    line = LineUp(("obj-2", "obj-1"), edge="left")
    assert renamed(line, mapping) == LineUp(("obj-12", "obj-11"), edge="left")
