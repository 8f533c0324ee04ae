"""``sati perceive --show``: the cloud, the table hull and the labelled boxes in meshcat."""

from __future__ import annotations

import numpy as np

from sati.core.perception_api import Segmentation

#: Distinct box colours (0xRRGGBB), cycled by object id.
PALETTE = (0xE6194B, 0x3CB44B, 0x4363D8, 0xF58231, 0x911EB4, 0x46F0F0, 0xF032E6, 0xBCF60C)


def box_transform(centroid: np.ndarray, orientation: np.ndarray) -> np.ndarray:
    """The 4x4 pose of a box from its centre and quaternion (x, y, z, w)."""
    x, y, z, w = (float(v) for v in orientation)
    r = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])
    t = np.eye(4)
    t[:3, :3] = r
    t[:3, 3] = centroid
    return t


def _scene_text(text: str, font_size: int = 96):
    """meshcat's ``_text`` texture: the viewer draws the text on a canvas."""
    import meshcat.geometry as g

    class SceneText(g.Texture):
        def lower(self, object_data: dict) -> dict:
            return {"uuid": self.uuid, "type": "_text", "text": text, "font_size": font_size,
                    "font_face": "sans-serif"}

    return SceneText()


def draw(vis, xyz: np.ndarray, rgb: np.ndarray | None, seg: Segmentation, *, to_world: np.ndarray | None = None,
         frame: np.ndarray | None = None, labels: list[str] | None = None) -> None:
    """Sends the scene to a meshcat Visualizer under ``perception/``.

    Args:
        vis: a ``meshcat.Visualizer``.
        xyz: the (height, width, 3) cloud in the sensor frame.
        rgb: its colours or None.
        seg: the segment result.
        to_world: 4x4 sensor-to-world pose when seg.frame is "world" (to place the cloud).
        frame: 4x4 pose applied to everything (p_shown = frame p_result), e.g. the inverse of
            the table frame to show the table horizontal.
        labels: one label per object (default: the object ids).
    """
    import meshcat.geometry as g
    import meshcat.transformations as tf

    root = vis["perception"]
    root.delete()
    if frame is not None:
        root.set_transform(np.asarray(frame, dtype=float))
    valid = np.isfinite(xyz).all(axis=-1)  # any layout: (h, w, 3) or (1, n, 3)
    points = xyz[valid].astype(np.float32)
    colours = (rgb[valid].astype(np.float32) / 255.0) if rgb is not None else np.full_like(points, 0.7)
    cloud_node = root["cloud"]
    cloud_node.set_object(g.PointCloud(points.T, colours.T, size=0.003))
    if seg.frame == "world" and to_world is not None:
        cloud_node.set_transform(to_world)
    hull = seg.table.hull
    if len(hull):
        loop = np.vstack([hull, hull[:1]]).astype(np.float32)
        root["table_hull"].set_object(g.Line(g.PointsGeometry(loop.T), g.LineBasicMaterial(color=0x00FF00, linewidth=3)))
    names = labels if labels is not None else [str(o.id) for o in seg.objects]
    for obj, name in zip(seg.objects, names):
        colour = PALETTE[obj.id % len(PALETTE)]
        node = root["objects"][str(obj.id)]
        node["box"].set_object(g.Box(obj.size.tolist()), g.MeshLambertMaterial(color=colour, opacity=0.4, transparent=True))
        node.set_transform(box_transform(obj.centroid, obj.orientation))
        label = node["label"]
        label.set_object(g.Box([0.08, 0.001, 0.04]), g.MeshBasicMaterial(map=_scene_text(name), transparent=True))
        label.set_transform(tf.translation_matrix([0.0, 0.0, float(obj.size[2]) / 2 + 0.03]))
