"""A URDF's kinematic tree and visual geometry, with forward kinematics for the renderer.

Only what drawing needs: links with their visuals (mesh, box, cylinder, sphere; origin,
scale, colour) and joints (fixed, revolute, continuous, prismatic, with ``<mimic>``).
Poses are 4x4 homogeneous matrices in the URDF root link's frame (SATI: world = base_link).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

#: Colour of a visual with no material colour (RGBA).
DEFAULT_RGBA = (0.8, 0.8, 0.8, 1.0)


class UrdfError(ValueError):
    """The URDF cannot be used for drawing; the message names the file and the element."""


@dataclass(frozen=True)
class Visual:
    """One ``<visual>`` of a link.

    Attributes:
        kind: "mesh", "box", "cylinder" or "sphere".
        origin: 4x4 pose of the geometry in its link frame.
        mesh: absolute path of the mesh file (kind "mesh").
        scale: per-axis mesh scale.
        size: box extents (m), or (radius, length, 0) for a cylinder, (radius, 0, 0) a sphere.
        rgba: material colour, 0..1.
    """

    kind: str
    origin: np.ndarray
    mesh: Path | None = None
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    size: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rgba: tuple[float, float, float, float] = DEFAULT_RGBA


@dataclass(frozen=True)
class Joint:
    """One ``<joint>``: its type, parent and child link, origin, axis and mimic."""

    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray
    mimic: tuple[str, float, float] | None = None  #: (joint, multiplier, offset)


@dataclass
class UrdfModel:
    """Links, visuals and joints of one URDF, in topological order (parents first)."""

    root: str
    links: list[str]
    visuals: dict[str, list[Visual]]
    joints: list[Joint] = field(default_factory=list)

    @classmethod
    def load(cls, path: Path | str) -> UrdfModel:
        """Reads ``path``; mesh file names are resolved relative to its directory.

        Raises:
            UrdfError: the file is not a URDF, or the joints do not form a tree.
        """
        path = Path(path)
        try:
            robot = ET.parse(path).getroot()
        except (OSError, ET.ParseError) as e:
            raise UrdfError(f"{path}: cannot read the URDF: {e}") from e
        materials = {m.get("name"): _rgba(m) for m in robot.findall("material")}
        visuals = {
            link.get("name"): [_visual(v, path.parent, materials) for v in link.findall("visual")]
            for link in robot.findall("link")
        }
        joints = [_joint(j, path) for j in robot.findall("joint")]
        children = {j.child for j in joints}
        roots = [name for name in visuals if name not in children]
        if len(roots) != 1:
            raise UrdfError(f"{path}: expected one root link, found {roots}")
        return cls(roots[0], list(visuals), visuals, _topological(roots[0], joints, path))

    def forward_kinematics(self, positions: dict[str, float]) -> dict[str, np.ndarray]:
        """Pose of every link in the root frame for the given joint positions.

        Args:
            positions: joint name -> position (rad or m); missing joints are at 0, mimic
                joints follow their leader unless given.

        Returns:
            link name -> 4x4 pose.
        """
        poses = {self.root: np.eye(4)}
        for j in self.joints:
            q = positions.get(j.name)
            if q is None and j.mimic is not None:
                leader, mult, offset = j.mimic
                q = positions.get(leader, 0.0) * mult + offset
            poses[j.child] = poses[j.parent] @ j.origin @ _motion(j, float(q or 0.0))
        return poses


def _motion(j: Joint, q: float) -> np.ndarray:
    if j.type in ("revolute", "continuous"):
        return _axis_angle(j.axis, q)
    if j.type == "prismatic":
        m = np.eye(4)
        m[:3, 3] = j.axis * q
        return m
    return np.eye(4)


def _axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    x, y, z = axis
    c, s, t = math.cos(angle), math.sin(angle), 1.0 - math.cos(angle)
    m = np.eye(4)
    m[:3, :3] = [
        [t * x * x + c, t * x * y - s * z, t * x * z + s * y],
        [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
        [t * x * z - s * y, t * y * z + s * x, t * z * z + c],
    ]
    return m


def origin_matrix(xyz: tuple[float, ...], rpy: tuple[float, ...]) -> np.ndarray:
    """4x4 pose from a URDF origin: translation ``xyz`` (m), fixed-axis roll-pitch-yaw (rad)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    m = np.eye(4)
    m[:3, :3] = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
    m[:3, 3] = xyz
    return m


def _floats(text: str | None, n: int, default: float = 0.0) -> tuple[float, ...]:
    if not text:
        return (default,) * n
    values = tuple(float(v) for v in text.split())
    if len(values) != n:
        raise UrdfError(f"expected {n} numbers, got {text!r}")
    return values


def _origin(elem: ET.Element | None) -> np.ndarray:
    o = elem.find("origin") if elem is not None else None
    if o is None:
        return np.eye(4)
    return origin_matrix(_floats(o.get("xyz"), 3), _floats(o.get("rpy"), 3))


def _rgba(material: ET.Element) -> tuple[float, float, float, float] | None:
    c = material.find("color")
    return _floats(c.get("rgba"), 4) if c is not None else None  # type: ignore[return-value]


def _visual(v: ET.Element, base: Path, materials: dict) -> Visual:
    origin = _origin(v)
    rgba = DEFAULT_RGBA
    m = v.find("material")
    if m is not None:
        rgba = _rgba(m) or materials.get(m.get("name")) or DEFAULT_RGBA
    g = v.find("geometry")
    if g is None or len(g) == 0:
        raise UrdfError("a <visual> without <geometry>")
    shape = g[0]
    if shape.tag == "mesh":
        fname = shape.get("filename", "").removeprefix("file://")
        return Visual("mesh", origin, mesh=(base / fname).resolve(),
                      scale=_floats(shape.get("scale"), 3, 1.0), rgba=rgba)  # type: ignore[arg-type]
    if shape.tag == "box":
        return Visual("box", origin, size=_floats(shape.get("size"), 3), rgba=rgba)  # type: ignore[arg-type]
    if shape.tag == "cylinder":
        size = (float(shape.get("radius", 0)), float(shape.get("length", 0)), 0.0)
        return Visual("cylinder", origin, size=size, rgba=rgba)
    if shape.tag == "sphere":
        return Visual("sphere", origin, size=(float(shape.get("radius", 0)), 0.0, 0.0), rgba=rgba)
    raise UrdfError(f"unsupported visual geometry <{shape.tag}>")


def _joint(j: ET.Element, path: Path) -> Joint:
    name = j.get("name", "")
    parent, child = j.find("parent"), j.find("child")
    if parent is None or child is None:
        raise UrdfError(f"{path}: joint {name!r} lacks <parent> or <child>")
    axis_elem = j.find("axis")
    axis = np.array(_floats(axis_elem.get("xyz") if axis_elem is not None else None, 3))
    if not np.any(axis):
        axis = np.array([1.0, 0.0, 0.0])
    axis = axis / np.linalg.norm(axis)
    mimic_elem = j.find("mimic")
    mimic = None
    if mimic_elem is not None:
        mimic = (mimic_elem.get("joint", ""), float(mimic_elem.get("multiplier", 1.0)),
                 float(mimic_elem.get("offset", 0.0)))
    return Joint(name, j.get("type", "fixed"), parent.get("link", ""), child.get("link", ""),
                 _origin(j), axis, mimic)


def _topological(root: str, joints: list[Joint], path: Path) -> list[Joint]:
    by_parent: dict[str, list[Joint]] = {}
    for j in joints:
        by_parent.setdefault(j.parent, []).append(j)
    ordered: list[Joint] = []
    stack = [root]
    while stack:
        link = stack.pop()
        for j in by_parent.get(link, []):
            ordered.append(j)
            stack.append(j.child)
    if len(ordered) != len(joints):
        raise UrdfError(f"{path}: the joints do not form one tree rooted at {root!r}")
    return ordered
