"""The random scene generator without physics: seeded, varied, apart, in reach, graspable,
named as a person (and the engine's namer) would name them, and strict about its arguments."""

from __future__ import annotations

import dataclasses
import itertools
import math

import pytest

from sati.engine.naming import colour_name, shape_name
from sati.sim import SceneError, load_scene
from sati.sim.grasp_clearance import grasp_blockers
from sati.sim.placement import Placement, footprint, place_objects, polygon_distance
from sati.sim.reach import arms_reaching
from sati.sim.scene_generator import KINDS, GeneratorParams, generate_scene

SEEDS = range(25)


def _placed(scene):
    placements = place_objects(scene, 0)
    return [(o, placements[o.name]) for o in scene.objects]


def test_same_seed_same_scene_and_different_seeds_different_scenes():
    assert generate_scene(7) == generate_scene(7)
    scenes = [generate_scene(s) for s in SEEDS]
    layouts = {tuple((o.name, o.size, o.position_xy) for o in sc.objects) for sc in scenes}
    assert len(layouts) == len(scenes)


def test_scenes_have_3_to_10_objects_of_every_kind_with_realistic_properties():
    counts, kinds = set(), set()
    for seed in SEEDS:
        dut = generate_scene(seed)
        counts.add(len(dut.objects))
        assert 3 <= len(dut.objects) <= 10
        assert len({o.colour for o in dut.objects}) == len(dut.objects)
        for o in dut.objects:
            kinds.add(o.name.split("_")[1])
            assert 0.025 <= min(o.size[:2]) <= 0.065, o.name  # fits the 8 cm gripper
            assert max(o.size) <= 0.30, o.name
            assert o.size[2] <= 2.0 * min(o.size[:2]) + 1e-9, o.name  # stands stably
            volume = o.size[0] * o.size[1] * o.size[2] * (math.pi / 4 if o.shape == "cylinder" else 1)
            assert 350 <= o.mass / volume <= 950, o.name  # kg/m³: wood to dense plastic
            assert 0.7 <= o.friction <= 1.0
    assert kinds == set(KINDS)
    assert min(counts) <= 4 and max(counts) >= 9  # the range is used, not one count


def test_names_are_the_words_the_engine_uses_for_what_it_sees():
    for seed in SEEDS:
        for o in generate_scene(seed).objects:
            word, kind = o.name.split("_")
            assert colour_name(o.colour) == word, o.name
            assert shape_name(o.size, round_footprint=o.shape == "cylinder") == kind, o.name


def test_objects_are_apart_on_the_table_in_reach_and_leave_room_for_the_fingers():
    for seed in SEEDS:
        dut = generate_scene(seed)
        placed = _placed(dut)
        t = dut.table
        for o, p in placed:
            poly = footprint(o, p)
            assert poly[:, 0].min() >= t.center_xy[0] - t.size[0] / 2 + 0.05 - 1e-9, o.name
            assert poly[:, 0].max() <= t.center_xy[0] + t.size[0] / 2 - 0.05 + 1e-9, o.name
            assert abs(poly[:, 1]).max() <= t.size[1] / 2 - 0.05 + 1e-9, o.name
            assert arms_reaching(p.x, p.y), o.name
            assert grasp_blockers(o, p, [q for q in placed if q[0] is not o]) == [], o.name
        for (a, pa), (b, pb) in itertools.combinations(placed, 2):
            assert polygon_distance(footprint(a, pa), footprint(b, pb)) >= 0.03 - 1e-9, (a.name, b.name)


def test_clearance_check_sees_a_neighbour_in_the_way_of_the_fingers():
    cube = generate_scene(0).objects[0]
    cube = dataclasses.replace(cube, name="a", shape="box", size=(0.04, 0.04, 0.04))
    other = dataclasses.replace(cube, name="b")
    here = Placement(0.6, 0.0, 0.0)
    assert grasp_blockers(cube, here, [(other, Placement(0.6, 0.07, 0.0))]) == []  # x is free
    boxed_in = [(other, Placement(0.6, 0.07, 0.0)), (dataclasses.replace(cube, name="c"),
                                                     Placement(0.67, 0.0, 0.0))]  # fmt: skip
    # Fingers along x meet c, along y they meet b: either answer names a real blocker.
    assert grasp_blockers(cube, here, boxed_in) in (["b"], ["c"])


@pytest.mark.parametrize(
    ("seed", "message"),
    [(-1, "non-negative integer, got -1"), (1.5, "got 1.5"), (True, "got True"), ("3", "got '3'")],
)
def test_bad_seed_is_refused(seed, message):
    with pytest.raises(SceneError, match=message):
        generate_scene(seed)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"min_objects": 0}, "min_objects must be an integer 1..10, got 0"),
        ({"max_objects": 11}, "max_objects must be an integer 1..10, got 11"),
        ({"min_objects": 6, "max_objects": 4}, "min_objects (6) exceeds max_objects (4)"),
        ({"kinds": ("sphere",)}, "kinds must be a non-empty tuple of cube, box, stick, cylinder"),
        ({"kinds": ()}, "kinds must be a non-empty tuple"),
        ({"cube_edge": (0.06, 0.03)}, "cube_edge must be (low, high) with 0 < low <= high"),
        ({"density": (float("nan"), 900.0)}, "density must be (low, high)"),
        ({"box_width": (0.05, 0.09)}, "box_width 0.05..0.09 m does not fit the gripper"),
        ({"min_gap": -0.01}, "min_gap must be a number >= 0, got -0.01"),
        ({"max_sticks": 1.5}, "max_sticks must be an integer >= 0"),
    ],
)
def test_bad_generator_parameters_are_refused_with_the_field_named(change, message):
    with pytest.raises(SceneError) as err:
        GeneratorParams(**change)
    assert str(err.value) == f"random scene generator: {message}" or message in str(err.value)
    assert "\n" not in str(err.value)


def test_a_table_too_crowded_for_the_parameters_is_refused_plainly():
    crowded = GeneratorParams(min_objects=10, min_gap=0.3)
    with pytest.raises(SceneError, match=r"could not place 10 objects in reach"):
        generate_scene(0, crowded)


def test_random_is_not_a_scene_file():
    with pytest.raises(SceneError, match="generated, not a file"):
        load_scene("random")
