"""Every world shape's verdict against pybullet's, on the single Panda.

Each shape is placed at random near the hand of random arm states; the core's check_state
(exact shapes, clearance ignored) must agree with pybullet's signed distance wherever pybullet
is more than 2 mm from contact (its convex-hull margin and mesh hulls differ slightly).
"""

from __future__ import annotations

import numpy as np
import pytest

from sati import CoreError
from sati.bench.collision_judge import PybulletJudge
from sati.core import CoreProcess

BAND = 2e-3  # m: verdicts within this distance of contact are not compared
SHAPES = {
    "box": lambda rng: {"size": rng.uniform(0.02, 0.2, size=3).tolist()},
    "cylinder": lambda rng: {"radius": float(rng.uniform(0.01, 0.1)), "length": float(rng.uniform(0.02, 0.3))},
    "sphere": lambda rng: {"radius": float(rng.uniform(0.01, 0.12))},
    "capsule": lambda rng: {"radius": float(rng.uniform(0.01, 0.08)), "length": float(rng.uniform(0.02, 0.3))},
}



def _random_quaternion(rng: np.random.Generator) -> list[float]:
    q = rng.normal(size=4)
    return (q / np.linalg.norm(q)).tolist()


@pytest.mark.parametrize("kind", list(SHAPES))
def test_shape_verdicts_match_pybullet(core: CoreProcess, panda: dict, panda_judge: PybulletJudge, kind: str) -> None:
    rng = np.random.default_rng(list(SHAPES).index(kind) + 7)
    joints = panda["joints"][:7]
    names = [j["name"] for j in joints]
    compared = hits = 0
    for _ in range(60):
        q = [float(rng.uniform(j["lower"], j["upper"])) for j in joints]
        state = dict(zip(names, q))
        hand = core.fk(state, links=["panda_hand"])["panda_hand"][0]
        obj = {"id": "thing", "shape": kind, "position": (hand + rng.uniform(-0.15, 0.15, size=3)).tolist(),
               "orientation": _random_quaternion(rng), **SHAPES[kind](rng)}
        core.set_scene(clear=True, objects=[obj])
        panda_judge.set_boxes([obj])
        panda_judge.set_state(names, q)
        d_world = panda_judge.world_distance(margin=0.1)
        reply = core.check_state(state)
        world_hit = any("thing" in c["a"] + c["b"] for c in reply["collisions"])
        if abs(d_world) <= BAND:
            continue
        compared += 1
        hits += d_world < 0
        assert world_hit == (d_world < 0), (
            f"{kind}: core says {'collision' if world_hit else 'free'}, pybullet distance {d_world * 1e3:.1f} mm")
    assert compared >= 40 and 5 <= hits <= compared - 5, f"{compared} compared, {hits} in collision"


def test_unknown_shape_and_bad_radius_are_refused(core: CoreProcess, panda: dict) -> None:
    from sati.protocol.validate import ValidationError

    with pytest.raises(ValidationError, match=r"objects\[0\]\.shape' must be one of"):
        core.set_scene(objects=[{"id": "x", "shape": "torus", "radius": 0.1, "position": (1, 0, 0)}])
    with pytest.raises(ValidationError, match=r"objects\[0\]\.radius'"):
        core.set_scene(objects=[{"id": "x", "shape": "sphere", "radius": -0.1, "position": (1, 0, 0)}])
    with pytest.raises(CoreError) as e:  # the core's own check: a box needs its size
        core.set_scene(objects=[{"id": "x", "position": (1, 0, 0)}])
    assert e.value.code == "invalid_argument" and "size" in e.value.message
