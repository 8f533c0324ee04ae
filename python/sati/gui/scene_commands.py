"""meshcat commands for SATI's scene: the robot, the table, the cloud, the hull, the objects.

Every function returns meshcat-python command objects lowered to plain dicts (the form the
viewer's ``handle_command`` takes); :func:`encode` packs one the way meshcat's own server does
(umsgpack, typed arrays as msgpack ext types). Paths live under :data:`ROOT`; all poses are in
the world frame (z up), which is also the viewer's frame.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import meshcat.geometry as g
import numpy as np
import umsgpack
from meshcat.commands import Delete, SetObject, SetProperty, SetTransform
from meshcat.path import Path as MeshcatPath

from sati.gui.obj_mesh import load_obj
from sati.gui.urdf_model import UrdfModel, Visual

ROOT = "/meshcat/sati"
ROBOT = f"{ROOT}/robot"
OBJECTS = f"{ROOT}/objects"
CLOUD = f"{ROOT}/cloud"
HULL = f"{ROOT}/hull"
TABLE = f"{ROOT}/table"

Command = dict[str, Any]


@dataclass(frozen=True)
class SceneStyle:
    """How the scene is drawn.

    Attributes:
        cloud_max_points: the cloud is decimated to at most this many points for the browser.
        cloud_point_size: point size (m).
        cloud_below_table: points more than this below the perceived table top (the floor, the
            table's sides) are not drawn (m); None draws them all.
        object_opacity: opacity of the perceived boxes (0..1).
        table_rgba: table colour.
        hull_rgb: colour of the perceived table hull line.
        hull_lift: the hull is drawn this far above the perceived plane (m), to stay visible.
    """

    cloud_max_points: int = 40000
    cloud_point_size: float = 0.006
    cloud_below_table: float | None = 0.03
    object_opacity: float = 0.55
    table_rgba: tuple[float, float, float, float] = (0.62, 0.52, 0.42, 1.0)
    hull_rgb: tuple[float, float, float] = (1.0, 0.85, 0.1)
    hull_lift: float = 0.004


def path(p: str) -> MeshcatPath:
    """A meshcat Path from a slash-separated string."""
    return MeshcatPath(tuple(s for s in p.split("/") if s))


def encode(cmd: Command) -> bytes:
    """Packs a lowered command as meshcat's server does (one websocket binary frame)."""
    return umsgpack.packb(cmd)


def rgb_hex(rgb: Sequence[float]) -> int:
    """0..1 RGB to the 0xRRGGBB integer three.js materials take."""
    r, gr, b = (max(0, min(255, round(c * 255))) for c in rgb[:3])
    return (r << 16) | (gr << 8) | b


def pose_matrix(position: Sequence[float], orientation: Sequence[float]) -> np.ndarray:
    """4x4 pose from a position (m) and a quaternion (x, y, z, w)."""
    x, y, z, w = orientation
    n = math.sqrt(x * x + y * y + z * z + w * w) or 1.0
    x, y, z, w = x / n, y / n, z / n, w / n
    m = np.eye(4)
    m[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    m[:3, 3] = position
    return m


def robot_objects(model: UrdfModel) -> list[Command]:
    """set_object commands for every visual of every link (drawn at the link's frame)."""
    cmds: list[Command] = []
    for link in model.links:
        for i, visual in enumerate(model.visuals[link]):
            for j, (geom, colour) in enumerate(_visual_geometries(visual)):
                material = g.MeshPhongMaterial(color=colour, reflectivity=0.3)
                p = f"{ROBOT}/{link}/v{i}_{j}"
                cmds.append(SetObject(geom, material, path(p)).lower())
                cmds.append(SetTransform(visual.origin @ _scale(visual), path(p)).lower())
    return cmds


def robot_transforms(model: UrdfModel, positions: dict[str, float]) -> tuple[list[str], list[list[float]]]:
    """Paths and column-major 4x4 matrices (meshcat's set_transform layout) of every link."""
    poses = model.forward_kinematics(positions)
    links = [link for link in model.links if model.visuals[link]]
    return [f"{ROBOT}/{link}" for link in links], [column_major(poses[link]) for link in links]


def table_object(center_xy: Sequence[float], size_xy: Sequence[float], top_z: float,
                 style: SceneStyle = SceneStyle(), thickness: float = 0.04) -> list[Command]:
    """The table top as a box whose top face is at ``top_z`` (m)."""
    m = np.eye(4)
    m[:3, 3] = (center_xy[0], center_xy[1], top_z - thickness / 2)
    material = g.MeshLambertMaterial(color=rgb_hex(style.table_rgba))
    return [
        SetObject(g.Box([size_xy[0], size_xy[1], thickness]), material, path(TABLE)).lower(),
        SetTransform(m, path(TABLE)).lower(),
    ]


def cloud_object(xyz: np.ndarray, rgb: np.ndarray, style: SceneStyle = SceneStyle(),
                 seed: int = 0, table_z: float | None = None) -> Command:
    """The coloured cloud, decimated to ``style.cloud_max_points`` (a seeded random subset).

    Args:
        xyz: (N, 3) points, world frame (m); non-finite rows are dropped.
        rgb: (N, 3) uint8 colours.
        table_z: height of the perceived table top (m), for ``style.cloud_below_table``.
    """
    xyz = np.asarray(xyz, dtype=np.float32).reshape(-1, 3)
    rgb = np.asarray(rgb).reshape(-1, 3)
    keep = np.all(np.isfinite(xyz), axis=1)
    if table_z is not None and style.cloud_below_table is not None:
        keep &= xyz[:, 2] >= table_z - style.cloud_below_table
    xyz, rgb = xyz[keep], rgb[keep]
    if len(xyz) > style.cloud_max_points:
        idx = np.random.default_rng(seed).choice(len(xyz), style.cloud_max_points, replace=False)
        idx.sort()
        xyz, rgb = xyz[idx], rgb[idx]
    colours = (rgb.astype(np.float32) / 255.0) if rgb.dtype == np.uint8 else rgb.astype(np.float32)
    geom = g.PointsGeometry(np.ascontiguousarray(xyz.T), np.ascontiguousarray(colours.T))
    return SetObject(geom, g.PointsMaterial(size=style.cloud_point_size), path(CLOUD)).lower()


def hull_object(hull: Sequence[Sequence[float]], normal: Sequence[float],
                style: SceneStyle = SceneStyle()) -> Command:
    """The perceived table hull as a closed line, lifted along the normal to stay visible."""
    pts = np.asarray(hull, dtype=np.float32).reshape(-1, 3)
    n = np.asarray(normal, dtype=np.float32).reshape(3)
    pts = pts + n / (np.linalg.norm(n) or 1.0) * style.hull_lift
    geom = g.PointsGeometry(np.ascontiguousarray(pts.T))
    material = g.LineBasicMaterial(color=rgb_hex(style.hull_rgb), linewidth=3)
    return SetObject(g.LineLoop(geom, material), path=path(HULL)).lower()


def object_commands(obj: Any, style: SceneStyle = SceneStyle()) -> list[Command]:
    """A perceived object's box (a translucent box of its colour) at its pose.

    ``obj`` is anything with ``id``, ``position``, ``orientation``, ``size``, ``color``.
    """
    p = f"{OBJECTS}/{obj.id}"
    material = g.MeshPhongMaterial(color=rgb_hex(obj.color), transparent=True,
                                   opacity=style.object_opacity)
    return [
        SetObject(g.Box(list(obj.size)), material, path(p)).lower(),
        SetTransform(pose_matrix(obj.position, obj.orientation), path(p)).lower(),
    ]


def delete(p: str) -> Command:
    """Removes ``p`` and everything under it."""
    return Delete(path(p)).lower()


def visible(p: str, on: bool) -> Command:
    """Shows or hides ``p``."""
    return SetProperty("visible", bool(on), path(p)).lower()


def object_updates(previous: Iterable[str], objects: Iterable[Any],
                   style: SceneStyle = SceneStyle()) -> list[Command]:
    """Commands that turn the drawn set of object ids ``previous`` into ``objects``."""
    objects = list(objects)
    current = {o.id for o in objects}
    cmds = [delete(f"{OBJECTS}/{oid}") for oid in previous if oid not in current]
    for o in objects:
        cmds += object_commands(o, style)
    return cmds


def _visual_geometries(v: Visual) -> list[tuple[g.Geometry, int]]:
    colour = rgb_hex(v.rgba)
    if v.kind == "box":
        return [(g.Box(list(v.size)), colour)]
    if v.kind == "sphere":
        return [(g.Sphere(v.size[0]), colour)]
    if v.kind == "cylinder":
        return [(g.Cylinder(v.size[1], v.size[0]), colour)]  # meshcat: along y, fixed below
    by_colour: dict[int, list] = {}
    for part in load_obj(v.mesh):
        c = rgb_hex(part.rgb) if part.rgb is not None else colour
        by_colour.setdefault(c, []).append(part)
    out = []
    for c, parts in by_colour.items():
        verts, faces, base = [], [], 0
        for part in parts:
            verts.append(part.vertices)
            faces.append(part.faces + base)
            base += len(part.vertices)
        out.append((g.TriangularMeshGeometry(np.vstack(verts), np.vstack(faces)), c))
    return out


def _scale(v: Visual) -> np.ndarray:
    m = np.eye(4)
    if v.kind == "mesh":
        m[0, 0], m[1, 1], m[2, 2] = v.scale
    elif v.kind == "cylinder":  # three.js cylinders run along y; URDF's along z
        m[:3, :3] = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
    return m


def column_major(m: np.ndarray) -> list[float]:
    """A 4x4 pose as meshcat's set_transform wants it (column-major, 16 floats)."""
    return [round(float(x), 6) for x in m.T.flatten()]
