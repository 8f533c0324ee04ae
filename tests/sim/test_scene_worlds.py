"""Every named scene and 20+ random seeds as pybullet worlds: loaded, objects apart (pybullet's
own distance query), at rest and upright after the reset's settling, each graspable from above
by an arm according to the real core's IK; generated scenes repeat with their seed."""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator

import numpy as np
import pybullet
import pytest

from sati.sim import Simulation, available_scenes, generate_scene

RANDOM_SEEDS = range(22)
#: Objects placed beyond reach on purpose (for refusal tests).
OUT_OF_REACH = {("far_reach", "far_box")}
#: At rest: over one more simulated second no object's centre moves more than this (m) ...
REST_MOTION = 0.001
#: ... nor turns more than this (rad).
REST_TURN = math.radians(0.5)


@pytest.fixture(scope="module")
def random_sim() -> Iterator[Simulation]:
    """One simulation of a generated scene; tests reset() it to other seeds."""
    with Simulation("random", seed=0) as s:
        yield s


def _worlds(random_sim: Simulation) -> Iterator[tuple[str, Simulation]]:
    for name in available_scenes():
        with Simulation(name, seed=0) as sim:
            yield name, sim
    for seed in RANDOM_SEEDS:
        random_sim.reset(seed)
        yield f"random seed {seed}", random_sim


def _angle(q1, q2) -> float:
    return 2 * math.acos(min(1.0, abs(float(np.dot(q1, q2)))))


def test_objects_are_apart_at_rest_and_upright_after_the_reset(random_sim):
    for label, sim in _worlds(random_sim):
        names = sim.object_names()
        gap = sim.scene.randomise.min_gap
        for a, b in itertools.combinations(names, 2):
            closest = pybullet.getClosestPoints(sim.world.body(a), sim.world.body(b), 1.0,
                                                physicsClientId=sim.client)  # fmt: skip
            assert min(c[8] for c in closest) >= gap - 0.003, (label, a, b)  # m
        before = {n: sim.object_pose(n) for n in names}
        sim.step(round(1.0 / sim.params.time_step))
        for n in names:
            pos, orn = sim.object_pose(n)
            assert np.linalg.norm(np.subtract(pos, before[n][0])) < REST_MOTION, (label, n)
            assert _angle(orn, before[n][1]) < REST_TURN, (label, n)
            top = sim.scene.table.top_z + sim.object_info(n).size[2] / 2
            assert abs(pos[2] - top) < 0.002, (label, n)  # standing on the table
            assert _angle(orn, pybullet.getQuaternionFromEuler(
                [0.0, 0.0, pybullet.getEulerFromQuaternion(orn)[2]])) < math.radians(1), (label, n)


def test_every_object_is_graspable_from_above_by_an_arm_per_the_core_ik(random_sim, reaching_arm):
    for label, sim in _worlds(random_sim):
        for n in sim.object_names():
            arm = reaching_arm(sim, n)
            if (sim.scene.name, n) in OUT_OF_REACH:
                assert arm is None, (label, n)
            else:
                assert arm is not None, (label, n)


def test_a_generated_scene_repeats_with_its_seed_and_changes_with_another(random_sim):
    with Simulation("random", seed=5) as a, Simulation("random", seed=5) as b:
        assert a.scene == b.scene == generate_scene(5)
        for n in a.object_names():
            assert np.allclose(a.object_pose(n)[0], b.object_pose(n)[0], atol=1e-9), n
    random_sim.reset(5)
    five = {n: random_sim.object_info(n) for n in random_sim.object_names()}
    random_sim.reset(6)
    six = {n: random_sim.object_info(n) for n in random_sim.object_names()}
    assert five != six
    assert random_sim.scene == generate_scene(6)
    random_sim.reset()  # the same seed again: the same scene
    assert {n: random_sim.object_info(n) for n in random_sim.object_names()} == six
    bodies = pybullet.getNumBodies(physicsClientId=random_sim.client)
    assert bodies == 3 + len(six)  # floor, table, robot and the objects: old bodies are gone


def test_a_bad_seed_for_a_generated_scene_is_refused_plainly():
    from sati.sim import SceneError

    with pytest.raises(SceneError, match="seed must be a non-negative integer, got -3"):
        Simulation("random", seed=-3)
