"""Perception on the Python side: reading PCD files, synthetic RGB-D scenes for tests and
benchmarks, accuracy evaluation, the Open3D peer of the benchmark, and the meshcat view of
``sati perceive --show``. The pipeline itself runs in the core (op ``segment``)."""

from sati.perception.pcd import PcdCloud, PcdError, read_pcd, write_pcd
from sati.perception.synthetic import (
    Camera,
    RenderedScene,
    Scene,
    SceneBox,
    SceneCylinder,
    render,
    tabletop,
)

__all__ = [
    "Camera", "PcdCloud", "PcdError", "RenderedScene", "Scene", "SceneBox", "SceneCylinder",
    "read_pcd", "render", "tabletop", "write_pcd",
]
