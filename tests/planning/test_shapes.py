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
    "convex_mesh": lambda rng: {"vertices": rng.uniform(-0.1, 0.1, size=(12, 3)).tolist()},
    "mesh": lambda rng: _open_box(rng.uniform(0.04, 0.25, size=3)),
}


def _open_box(size: np.ndarray) -> dict:
    """A box without its top (a tray): concave, its inside is free."""
    hx, hy, hz = size / 2
    v = [(-hx, -hy, -hz), (hx, -hy, -hz), (hx, hy, -hz), (-hx, hy, -hz),
         (-hx, -hy, hz), (hx, -hy, hz), (hx, hy, hz), (-hx, hy, hz)]
    faces = [(0, 2, 1), (0, 3, 2),                      # bottom
             (0, 1, 5), (0, 5, 4), (1, 2, 6), (1, 6, 5),  # sides
             (2, 3, 7), (2, 7, 6), (3, 0, 4), (3, 4, 7)]
    return {"vertices": v, "triangles": faces}



def _random_quaternion(rng: np.random.Generator) -> list[float]:
    q = rng.normal(size=4)
    return (q / np.linalg.norm(q)).tolist()


def _random_arm_states(core: CoreProcess, panda: dict, rng: np.random.Generator, count: int):
    """count random arm states: (joint names, positions, state dict, hand position) each."""
    joints = panda["joints"][:7]
    names = [j["name"] for j in joints]
    for _ in range(count):
        q = [float(rng.uniform(j["lower"], j["upper"])) for j in joints]
        state = dict(zip(names, q))
        yield names, q, state, core.fk(state, links=["panda_hand"])["panda_hand"][0]


@pytest.mark.parametrize("kind", list(SHAPES))
def test_shape_verdicts_match_pybullet(core: CoreProcess, panda: dict, panda_judge: PybulletJudge, kind: str) -> None:
    rng = np.random.default_rng(list(SHAPES).index(kind) + 7)
    compared = hits = 0
    for names, q, state, hand in _random_arm_states(core, panda, rng, 60):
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


def test_a_mesh_file_gives_the_verdicts_of_its_inline_vertices(core: CoreProcess, panda: dict, tmp_path) -> None:
    """A tray as an OBJ file read by the core and scaled gives, at every placement, the verdict
    of the same tray sent inline at that scale; both occur, hits and misses."""
    rng = np.random.default_rng(11)
    tray = _open_box(np.array([0.3, 0.3, 0.2]))
    path = tmp_path / "tray.obj"
    path.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in tray["vertices"])
                    + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in tray["triangles"]))
    inline = {"shape": "mesh", "vertices": (np.asarray(tray["vertices"]) * 0.8).tolist(),
              "triangles": tray["triangles"]}
    from_file = {"shape": "mesh", "file": str(path), "scale": (0.8, 0.8, 0.8)}
    joints = panda["joints"][:7]
    names = [j["name"] for j in joints]
    verdicts = []
    for _ in range(30):
        state = dict(zip(names, (float(rng.uniform(j["lower"], j["upper"])) for j in joints)))
        hand = core.fk(state, links=["panda_hand"])["panda_hand"][0]
        where = {"position": (hand + rng.uniform(-0.4, 0.4, size=3)).tolist(),
                 "orientation": _random_quaternion(rng)}
        pair = []
        for shape in (inline, from_file):
            core.set_scene(clear=True, objects=[{"id": "tray", **shape, **where}])
            pair.append(any("tray" in c["a"] + c["b"] for c in core.check_state(state)["collisions"]))
        assert pair[0] == pair[1], f"inline says {pair[0]}, the file says {pair[1]}"
        verdicts.append(pair[0])
    assert 3 <= sum(verdicts) <= len(verdicts) - 3


def test_bad_meshes_are_refused_with_a_clear_message(core: CoreProcess, panda: dict, tmp_path) -> None:
    cases = [
        ({"shape": "mesh", "vertices": [0, 0, 0, 1, 0, 0, 0, 1, 0], "triangles": [0, 1, 7]}, "triangle index"),
        ({"shape": "mesh", "vertices": [0, 0, 0, 1, 0], "triangles": [0, 1, 2]}, "x, y, z per vertex"),
        ({"shape": "mesh", "vertices": [0, 0, 0, 1, 0, 0, 0, 1, 0]}, "no triangles"),
        ({"shape": "convex_mesh", "file": str(tmp_path / "missing.stl")}, "mesh 'x'"),
    ]
    for obj, words in cases:
        with pytest.raises(CoreError) as e:
            core.set_scene(objects=[{"id": "x", "position": (1, 0, 0), **obj}])
        assert e.value.code == "invalid_argument" and words in e.value.message, e.value.message
        assert "\n" not in e.value.message
    assert core.ping() is not None  # still serving


@pytest.mark.parametrize("kind", list(SHAPES))
def test_attached_shape_verdicts_match_pybullet(core: CoreProcess, panda: dict, panda_judge: PybulletJudge,
                                                kind: str) -> None:
    """Each shape held in the hand, against a box placed near it: the core's verdict on that pair
    agrees with pybullet's distance between the two bodies outside the ±2 mm band."""
    rng = np.random.default_rng(list(SHAPES).index(kind) + 31)
    compared = hits = 0
    for names, q, state, hand in _random_arm_states(core, panda, rng, 60):
        held = {"id": "thing", "shape": kind, "position": (hand + rng.uniform(-0.1, 0.1, size=3)).tolist(),
                "orientation": _random_quaternion(rng), **SHAPES[kind](rng)}
        box = {"id": "block", "size": rng.uniform(0.03, 0.15, size=3).tolist(),
               "position": (np.asarray(held["position"]) + rng.uniform(-0.15, 0.15, size=3)).tolist(),
               "orientation": _random_quaternion(rng)}
        core.set_state(state)  # attach poses are taken at the core's state
        core.set_scene(clear=True, objects=[box], attach=[{**held, "link": "panda_hand"}])
        panda_judge.set_boxes([held, box])
        d = panda_judge.body_distance(panda_judge.boxes["thing"], [panda_judge.boxes["block"]], margin=0.1)
        reply = core.check_state(state)
        hit = any({"attached 'thing'", "object 'block'"} <= {c["a"], c["b"]} for c in reply["collisions"])
        if abs(d) <= BAND:
            continue
        compared += 1
        hits += d < 0
        assert hit == (d < 0), f"held {kind}: core says {'collision' if hit else 'free'}, pybullet {d * 1e3:.1f} mm"
    assert compared >= 40 and 5 <= hits <= compared - 5, f"{compared} compared, {hits} in collision"


def test_a_world_cylinder_is_held_and_put_back_as_a_cylinder(core: CoreProcess, panda: dict) -> None:
    """Attaching a world cylinder keeps its shape, and so does detaching it: a probe touching its
    side collides with it, a probe in its bounding box's corner (off the cylinder) does not."""
    state = {j["name"]: 0.0 for j in panda["joints"][:7]}
    core.set_state(state)
    hand = core.fk(state, links=["panda_hand"])["panda_hand"][0]
    centre = np.asarray(hand) + [0.0, 0.0, -0.3]
    can = {"id": "can", "shape": "cylinder", "radius": 0.03, "length": 0.12, "position": centre.tolist()}
    side = {"id": "side", "shape": "sphere", "radius": 0.01, "position": (centre + [0.035, 0, 0]).tolist()}
    corner = {"id": "corner", "shape": "sphere", "radius": 0.008, "position": (centre + [0.027, 0.027, 0]).tolist()}

    def touching() -> set[str]:
        pairs = core.check_state(state)["collisions"]
        return {c["a"] + c["b"] for c in pairs if "attached 'can'" in (c["a"], c["b"])}

    core.set_scene(clear=True, objects=[can, side, corner])
    for _ in range(2):  # held, put back, held again
        core.set_scene(attach=[{"id": "can", "link": "panda_hand"}])
        found = touching()
        assert any("side" in f for f in found) and not any("corner" in f for f in found), found
        core.set_scene(detach=["can"])
        assert "can" in core.set_scene()["objects"]
