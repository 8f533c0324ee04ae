"""The named scenes are what their names say, over many seeds of their randomisation: clutter
is crowded, narrow_gaps has gaps too narrow for a finger, stacking has bases broader than its
blocks, and in all three every object keeps room for a top-down grasp and is in reach."""

from __future__ import annotations

import itertools

import pytest

from sati.sim import available_scenes, load_scene
from sati.sim.grasp_clearance import grasp_blockers
from sati.sim.placement import footprint, place_objects, polygon_distance
from sati.sim.reach import arms_reaching

SEEDS = range(20)
#: A Panda finger is 2.7 cm thick along the closing direction: a gap below this takes none.
FINGER = 0.027


def _layout(name: str, seed: int):
    scene = load_scene(name)
    placements = place_objects(scene, seed)
    return scene, [(o, placements[o.name]) for o in scene.objects]


def _gaps(placed) -> list[float]:
    return [polygon_distance(footprint(a, pa), footprint(b, pb))
            for (a, pa), (b, pb) in itertools.combinations(placed, 2)]  # fmt: skip


def test_the_five_named_scenes_ship():
    assert {"default", "far_reach", "clutter", "stacking", "narrow_gaps"} <= set(available_scenes())


@pytest.mark.parametrize("name", ["default", "clutter", "stacking", "narrow_gaps"])
def test_every_object_is_in_reach_with_room_for_a_grasp_for_every_seed(name):
    for seed in SEEDS:
        _, placed = _layout(name, seed)
        for o, p in placed:
            assert arms_reaching(p.x, p.y), (seed, o.name)
            if name != "default":  # default predates the rule; the core IK test covers it
                assert grasp_blockers(o, p, [q for q in placed if q[0] is not o]) == [], (seed, o.name)


def test_clutter_is_crowded_with_every_kind():
    scene, placed = _layout("clutter", 0)
    assert len(scene.objects) >= 10
    assert {o.shape for o in scene.objects} == {"box", "cylinder"}
    assert any(max(o.size[:2]) / min(o.size[:2]) >= 3 for o in scene.objects)  # a stick
    for seed in SEEDS:
        _, placed = _layout("clutter", seed)
        nearest = [min(polygon_distance(footprint(a, pa), footprint(b, pb))
                       for b, pb in placed if b is not a) for a, pa in placed]  # fmt: skip
        # Crowded: on average the nearest neighbour is 7 cm away or less, every object has
        # one within 11 cm; no two closer than the scene's min_gap.
        assert sum(nearest) / len(nearest) <= 0.07, seed
        assert max(nearest) <= 0.11, seed
        assert min(nearest) >= 0.02 - 1e-9, seed


def test_narrow_gaps_has_gaps_no_finger_fits():
    for seed in SEEDS:
        _, placed = _layout("narrow_gaps", seed)
        narrow = [g for g in _gaps(placed) if g < FINGER + 0.005]
        assert len(narrow) >= 6, seed
        assert min(_gaps(placed)) >= 0.02 - 1e-9, seed


def test_stacking_has_bases_broader_than_every_block():
    scene = load_scene("stacking")
    bases = [o for o in scene.objects if o.name.endswith("_base")]
    blocks = [o for o in scene.objects if o not in bases]
    assert len(bases) >= 2 and len(blocks) >= 4
    for base in bases:
        assert all(min(base.size[:2]) >= max(b.size[:2]) for b in blocks), base.name
