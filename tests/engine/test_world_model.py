"""Association of detections to stable ids, and object names (pure logic, no core needed)."""

from __future__ import annotations

import math

from sati.engine.naming import colour_name, shape_name
from sati.engine.world_model import WorldModel


def detection(x: float, y: float, size=(0.05, 0.05, 0.05), colour=(220, 30, 25), yaw: float = 0.0) -> dict:
    return {"centroid": [x, y, 0.775], "orientation": [0, 0, math.sin(yaw / 2), math.cos(yaw / 2)],
            "size": list(size), "point_count": 500, "mean_color": list(colour)}


def result(*objects: dict) -> dict:
    hull = [[0.35, -0.5, 0.75], [0.9, -0.5, 0.75], [0.9, 0.5, 0.75], [0.35, 0.5, 0.75]]
    return {"table": {"normal": [0, 0, 1], "centroid": [0.62, 0, 0.75], "hull": hull,
                      "coefficients": [0, 0, 1, -0.75]}, "objects": list(objects)}


def test_ids_survive_small_moves_and_reordering() -> None:
    dut = WorldModel()
    first = dut.update(result(detection(0.5, 0.2), detection(0.6, -0.2, colour=(30, 70, 220))))
    ids = {o.name: o.id for o in first}
    second = dut.update(result(detection(0.61, -0.19, colour=(30, 70, 220)), detection(0.51, 0.21)))
    assert {o.name: o.id for o in second} == ids


def test_expected_position_keeps_the_id_of_a_moved_object() -> None:
    dut = WorldModel()
    (red,) = dut.update(result(detection(0.5, 0.2)))
    dut.expect(red.id, (0.7, -0.3, 0.775))
    (moved,) = dut.update(result(detection(0.7, -0.3)))
    assert moved.id == red.id


def test_a_new_object_gets_a_new_id_and_a_unique_name() -> None:
    dut = WorldModel()
    (a,) = dut.update(result(detection(0.5, 0.2)))
    objects = dut.update(result(detection(0.5, 0.2), detection(0.7, -0.3)))
    assert len({o.id for o in objects}) == 2
    assert sorted(o.name for o in objects) == ["red cube", "red cube 2"]
    assert a.id in {o.id for o in objects}


def test_held_object_is_off_the_table() -> None:
    dut = WorldModel()
    (red,) = dut.update(result(detection(0.5, 0.2)))
    dut.set_held(red)
    assert dut.objects() == []
    assert dut.get(red.id) == red


def test_table_contains_with_margin() -> None:
    dut = WorldModel()
    dut.update(result())
    assert dut.table is not None
    assert dut.table.contains(0.6, 0.0, margin=0.05)
    assert not dut.table.contains(0.88, 0.0, margin=0.05)
    assert not dut.table.contains(1.2, 0.0)


def test_colour_and_shape_words() -> None:
    assert colour_name((0.85, 0.12, 0.10)) == "red"
    assert colour_name((0.15, 0.70, 0.20)) == "green"
    assert colour_name((0.12, 0.30, 0.85)) == "blue"
    assert colour_name((0.95, 0.85, 0.10)) == "yellow"
    assert colour_name((0.5, 0.5, 0.5)) == "grey"
    assert shape_name((0.25, 0.03, 0.03)) == "stick"
    assert shape_name((0.05, 0.05, 0.10), round_footprint=True) == "cylinder"
    assert shape_name((0.05, 0.05, 0.05)) == "cube"
    assert shape_name((0.06, 0.06, 0.04)) == "box"
