"""Small objects farther than 1 m are perceived: the stacking scene's 3.5 cm cube.

The smallest object is min_cluster_size points at 1 m and min_cluster_size / z^2 at a mean
depth z beyond (an object's pixel count falls as 1 / z^2). Judged by the simulator's scene:
every object of the scene is perceived, and the cube with its true size.
"""

from __future__ import annotations

import pytest

from sati.engine import Session
from sati.sim.scene import load_scene


@pytest.mark.parametrize("seed", [0, 1])
def test_stacking_scene_perceives_every_object_with_the_small_cube(seed: int) -> None:
    spec = load_scene("stacking")
    with Session(scene="stacking", headless=True, seed=seed, realtime=False) as session:
        objects = session.perceive()
    names = sorted(o.name for o in objects)
    assert len(objects) == len(spec.objects), names
    cubes = [o for o in objects if o.name.startswith("cyan")]
    assert len(cubes) == 1, names
    width, depth, height = sorted(cubes[0].size[:2], reverse=True) + [cubes[0].size[2]]
    assert width == pytest.approx(0.035, abs=0.01) and depth == pytest.approx(0.035, abs=0.01)
    assert height == pytest.approx(0.035, abs=0.01)
