"""The simulated head camera feeds the real core's ``segment``: the table and every object of
the default scene are found where the simulation put them."""

from __future__ import annotations

import numpy as np

from sati.sim import Simulation


def test_core_segments_every_object_of_the_simulated_cloud(sim: Simulation, core):
    sim.reset()
    cloud = sim.capture()

    seg = core.segment(
        cloud.xyz, cloud.rgb, sensor_position=cloud.position,
        sensor_orientation=cloud.orientation,
    )  # fmt: skip

    assert seg.frame == "world"
    assert np.degrees(np.arccos(abs(seg.table.normal[2]))) < 2.0  # table level within 2°
    assert abs(seg.table.centroid[2] - sim.scene.table.top_z) < 0.005  # m
    assert len(seg.objects) == len(sim.object_names())
    for name in sim.object_names():
        truth, _ = sim.object_pose(name)
        nearest = min(seg.objects, key=lambda o: np.linalg.norm(o.centroid - truth))
        assert np.linalg.norm(nearest.centroid - truth) < 0.015, name  # m
        height = sim.object_info(name).size[2]
        assert abs(nearest.size[2] - height) < 0.01, name  # m
