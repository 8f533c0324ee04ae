"""Wavefront OBJ meshes read into triangle arrays, one part per material, for the browser.

Only vertex positions, faces and the diffuse colour (``Kd``) of each ``usemtl`` material are
kept; normals are recomputed by the viewer. Polygons are fanned into triangles; line and point
elements are dropped (pybullet_data's ``link6.obj`` has some).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class MeshPart:
    """Triangles of one material.

    Attributes:
        vertices: (N, 3) float32 positions in the mesh frame (mesh units).
        faces: (M, 3) uint32 indices into ``vertices``.
        rgb: diffuse colour 0..1, or None when the OBJ names no material.
    """

    vertices: np.ndarray
    faces: np.ndarray
    rgb: tuple[float, float, float] | None


@lru_cache(maxsize=64)
def load_obj(path: Path) -> tuple[MeshPart, ...]:
    """Reads ``path`` into one :class:`MeshPart` per material (cached per path).

    Raises:
        OSError: the file cannot be read.
        ValueError: a face refers to a vertex that does not exist.
    """
    path = Path(path)
    positions: list[list[float]] = []
    faces_by_mtl: dict[str | None, list[list[int]]] = {}
    current: str | None = None
    mtllib: Path | None = None
    with path.open("r", encoding="utf-8", errors="replace") as f:
        for line in f:
            if line.startswith("v "):
                positions.append([float(x) for x in line.split()[1:4]])
            elif line.startswith("f "):
                idx = [int(tok.split("/")[0]) for tok in line.split()[1:]]
                tris = faces_by_mtl.setdefault(current, [])
                for k in range(1, len(idx) - 1):
                    tris.append([idx[0], idx[k], idx[k + 1]])
            elif line.startswith("usemtl"):
                current = line.split(maxsplit=1)[1].strip() if len(line.split()) > 1 else None
            elif line.startswith("mtllib"):
                mtllib = path.parent / line.split(maxsplit=1)[1].strip()
    colours = _read_mtl(mtllib) if mtllib is not None and mtllib.exists() else {}
    verts = np.asarray(positions, dtype=np.float32).reshape(-1, 3)
    parts = []
    for mtl, tris in faces_by_mtl.items():
        parts.append(_part(verts, np.asarray(tris, dtype=np.int64), colours.get(mtl), path))
    return tuple(parts)


def _part(verts: np.ndarray, tris: np.ndarray, rgb, path: Path) -> MeshPart:
    n = len(verts)
    tris = np.where(tris < 0, tris + n, tris - 1)  # OBJ is 1-based; negative is relative
    if tris.size and (tris.min() < 0 or tris.max() >= n):
        raise ValueError(f"{path}: a face refers to a vertex that does not exist")
    used, inverse = np.unique(tris.ravel(), return_inverse=True)
    return MeshPart(verts[used], inverse.reshape(-1, 3).astype(np.uint32), rgb)


def _read_mtl(path: Path) -> dict[str, tuple[float, float, float]]:
    colours: dict[str, tuple[float, float, float]] = {}
    name = None
    with path.open("r", encoding="utf-8", errors="replace") as f:
        for line in f:
            tok = line.split()
            if not tok:
                continue
            if tok[0] == "newmtl" and len(tok) > 1:
                name = tok[1]
            elif tok[0] == "Kd" and name is not None and len(tok) >= 4:
                colours[name] = (float(tok[1]), float(tok[2]), float(tok[3]))
    return colours
