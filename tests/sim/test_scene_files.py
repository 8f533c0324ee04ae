"""Scene files: the default scene, seeded randomisation, and errors that name the problem."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from sati.sim import SceneError, available_scenes, load_scene, parse_scene
from sati.sim.placement import footprint, place_objects

GOOD_OBJECT = """
[[objects]]
name = "a"
shape = "box"
size = [0.05, 0.05, 0.05]
colour = [1, 0, 0]
position = [0.6, 0.0]
"""


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "scene.toml"
    path.write_text(text)
    return path


def test_default_scene_has_six_varied_graspable_objects():
    dut = load_scene("default")
    assert "default" in available_scenes()
    assert len(dut.objects) >= 6
    shapes = {o.shape for o in dut.objects}
    assert shapes == {"box", "cylinder"}
    assert len({o.colour for o in dut.objects}) == len(dut.objects)
    assert len({o.size for o in dut.objects}) == len(dut.objects)
    for o in dut.objects:
        assert 0.03 <= min(o.size[0], o.size[1]) <= 0.06, o.name  # fits the 8 cm gripper
    assert any(max(o.size) >= 0.2 and min(o.size[:2]) <= 0.035 for o in dut.objects), "a tool"


def test_randomisation_is_seeded_and_keeps_objects_apart():
    scene = load_scene("default")
    a, b, c = place_objects(scene, 3), place_objects(scene, 3), place_objects(scene, 4)
    assert a == b
    assert a != c
    for seed in range(30):
        placed = place_objects(scene, seed)
        for obj in scene.objects:
            p = placed[obj.name]
            assert math.hypot(p.x - obj.position_xy[0], p.y - obj.position_xy[1]) <= 0.03 * 1.5
            poly = footprint(obj, p)
            assert poly[:, 0].min() >= 0.35 + 0.05 - 1e-9 and poly[:, 0].max() <= 0.90 - 0.05


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[table\nsize = 1", "not valid TOML"),
        ("[scene]\nname = 'x'\n", "needs at least one [[objects]]"),
        (GOOD_OBJECT.replace("colour", "colur"), "unknown key 'colur'"),
        (GOOD_OBJECT.replace('shape = "box"', 'shape = "sphere"'), "'shape' must be one of"),
        (GOOD_OBJECT.replace("[0.05, 0.05, 0.05]", "[0.05, -0.05, 0.05]"), "'size' must be 3"),
        (GOOD_OBJECT.replace("[0.05, 0.05, 0.05]", "[0.12, 0.10, 0.05]"), "for the Panda gripper"),
        (GOOD_OBJECT.replace("colour = [1, 0, 0]\n", ""), "'colour' is missing"),
        (GOOD_OBJECT.replace("[1, 0, 0]", "[255, 0, 0]"), "in [0, 1]"),
        (GOOD_OBJECT.replace("[0.6, 0.0]", "[0.6, 0.49]"), "hangs over the edge"),
        (GOOD_OBJECT + GOOD_OBJECT, "two objects are named 'a'"),
        (GOOD_OBJECT + GOOD_OBJECT.replace('"a"', '"b"'), "cannot place 'b'"),
        ("[table]\ntop_z = -1\n" + GOOD_OBJECT, "'top_z' must be a positive number"),
    ],
)
def test_bad_scene_file_is_refused_naming_the_problem(tmp_path, text, message):
    path = _write(tmp_path, text)
    with pytest.raises(SceneError) as err:
        scene = load_scene(path)
        place_objects(scene, 0)
    assert message in str(err.value)
    assert str(path) in str(err.value)


def test_unknown_scene_name_lists_the_available_ones():
    with pytest.raises(SceneError, match="no scene named 'nope'.*available: .*default"):
        load_scene("nope")


def test_entry_is_named_in_the_message():
    data = {"objects": [{"name": "ok", "shape": "box", "size": [0.05, 0.05, 0.05],
                         "colour": [1, 0, 0], "position": [0.6, 0.0]},
                        {"name": "bad one", "shape": "box", "size": [0.05, 0.05],
                         "colour": [1, 0, 0], "position": [0.6, 0.2]}]}  # fmt: skip
    with pytest.raises(SceneError, match=r"objects\[1\] \('bad one'\): 'size' must be 3"):
        parse_scene(data, source="inline")
