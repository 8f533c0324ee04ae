"""``sati perceive --png``: the camera image with the boxes and the table hull projected into
it, beside a top-down view of the table frame."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from sati.core.perception_api import DetectedObject, Segmentation
from sati.perception.canvas import Canvas
from sati.perception.evaluation import quaternion_to_matrix
from sati.perception.png import write_png
from sati.perception.table_frame import table_frame, to_table

#: Box colours (r, g, b), cycled by object index; the hull is green.
PALETTE = ((230, 25, 75), (60, 180, 75), (67, 99, 216), (245, 130, 49), (145, 30, 180), (70, 240, 240),
           (240, 50, 230), (188, 246, 12))
HULL_COLOUR = (0, 255, 0)
#: A VGA pinhole for clouds without an image layout (Kinect-class intrinsics).
DEFAULT_INTRINSICS = (525.0, 525.0, 319.5, 239.5, 640, 480)


def intrinsics(xyz: np.ndarray) -> tuple[float, float, float, float, int, int]:
    """(fx, fy, cx, cy, width, height) of an organized cloud: the least-squares pinhole that
    maps each finite point to its pixel; DEFAULT_INTRINSICS for an unorganized one."""
    h, w = xyz.shape[:2]
    if h < 3 or w < 3:
        return DEFAULT_INTRINSICS
    v, u = np.mgrid[0:h, 0:w]
    ok = np.isfinite(xyz).all(axis=-1) & (xyz[..., 2] > 1e-6)
    if ok.sum() < 10:
        return DEFAULT_INTRINSICS
    p = xyz[ok].astype(float)
    a = np.stack([p[:, 0] / p[:, 2], np.ones(len(p))], axis=1)
    fx, cx = np.linalg.lstsq(a, u[ok].astype(float), rcond=None)[0]
    b = np.stack([p[:, 1] / p[:, 2], np.ones(len(p))], axis=1)
    fy, cy = np.linalg.lstsq(b, v[ok].astype(float), rcond=None)[0]
    return float(fx), float(fy), float(cx), float(cy), w, h


def box_corners(obj: DetectedObject) -> np.ndarray:
    """The 8 corners (bottom four first, counter-clockwise) of an object's box, (8, 3)."""
    r = quaternion_to_matrix(np.asarray(obj.orientation))
    half = np.asarray(obj.size) / 2
    signs = np.array([[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1],
                      [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]], dtype=float)
    return np.asarray(obj.centroid) + (signs * half) @ r.T


_EDGES = ((0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4), (0, 4), (1, 5), (2, 6), (3, 7))


def _camera_panel(xyz: np.ndarray, rgb: np.ndarray | None, seg: Segmentation, labels: Sequence[str]) -> Canvas:
    fx, fy, cx, cy, w, h = intrinsics(xyz)

    def project(p: np.ndarray) -> np.ndarray:
        p = np.asarray(p, dtype=float).reshape(-1, 3)
        z = np.where(p[:, 2] > 1e-3, p[:, 2], np.nan)
        return np.stack([fx * p[:, 0] / z + cx, fy * p[:, 1] / z + cy], axis=1)

    if xyz.shape[0] >= 3 and xyz.shape[1] >= 3:
        image = rgb.copy() if rgb is not None else np.full(xyz.shape, 90, dtype=np.uint8)
        image[~np.isfinite(xyz).all(axis=-1)] //= 2
        canvas = Canvas(image)
    else:  # unorganized: splat the points through the default pinhole
        canvas = Canvas(np.zeros((h, w, 3), dtype=np.uint8))
        pts = xyz.reshape(-1, 3)
        ok = np.isfinite(pts).all(axis=1)
        col = rgb.reshape(-1, 3)[ok] if rgb is not None else np.full((int(ok.sum()), 3), 160, dtype=np.uint8)
        canvas.dots(project(pts[ok]), col)
    canvas.polyline(project(seg.table.hull), HULL_COLOUR, width=2)
    for k, obj in enumerate(seg.objects):
        uv = project(box_corners(obj))
        colour = PALETTE[k % len(PALETTE)]
        for i, j in _EDGES:
            canvas.line(uv[i], uv[j], colour, width=2)
        top = np.nanmin(uv[4:, 1]) if np.isfinite(uv[4:, 1]).any() else np.nan
        if np.isfinite(top):
            canvas.text(int(np.nanmean(uv[4:, 0])) - 10, int(top) - 16, labels[k], colour)
    canvas.text(4, 4, f"camera ({seg.method})", (255, 255, 255))
    return canvas


def _top_panel(xyz: np.ndarray, rgb: np.ndarray | None, seg: Segmentation, labels: Sequence[str], size: int) -> Canvas:
    frame = table_frame(seg)
    hull = to_table(seg.table.hull, frame)
    corners = [to_table(box_corners(o), frame) for o in seg.objects]
    extent = np.vstack([hull[:, :2]] + [c[:, :2] for c in corners]) if corners else hull[:, :2]
    lo, hi = extent.min(axis=0), extent.max(axis=0)
    centre, span = (lo + hi) / 2, float((hi - lo).max()) * 1.1 + 0.05
    scale = size / span

    def pixel(p: np.ndarray) -> np.ndarray:  # table x to the right, table y up in the picture
        p = np.asarray(p, dtype=float)
        return np.stack([(p[:, 0] - centre[0]) * scale + size / 2, size / 2 - (p[:, 1] - centre[1]) * scale], axis=1)

    canvas = Canvas(np.full((size, size, 3), 30, dtype=np.uint8))
    pts = xyz.reshape(-1, 3)
    ok = np.isfinite(pts).all(axis=1)
    step = max(1, int(ok.sum()) // 150000)
    sel = np.flatnonzero(ok)[::step]
    local = to_table(pts[sel], frame)
    keep = (local[:, 2] > -0.05) & (local[:, 2] < 0.6)
    col = rgb.reshape(-1, 3)[sel][keep] if rgb is not None else np.full((int(keep.sum()), 3), 160, dtype=np.uint8)
    order = np.argsort(local[keep, 2])  # higher points drawn last
    canvas.dots(pixel(local[keep][order]), col[order])
    canvas.polyline(pixel(hull), HULL_COLOUR, width=2)
    for k, c in enumerate(corners):
        colour = PALETTE[k % len(PALETTE)]
        foot = pixel(c[:4])
        canvas.polyline(foot, colour, width=2)
        canvas.text(int(foot[:, 0].mean()) - 10, int(foot[:, 1].min()) - 16, labels[k], colour)
    bar = round(0.1 * scale)
    canvas.line(np.array([10, size - 12]), np.array([10 + bar, size - 12]), (255, 255, 255), width=2)
    canvas.text(14 + bar, size - 22, "10 cm", (255, 255, 255))
    canvas.text(4, 4, "table frame, top-down", (255, 255, 255))
    return canvas


def draw_picture(path: str | Path, xyz: np.ndarray, rgb: np.ndarray | None, seg: Segmentation,
                 labels: Sequence[str] | None = None) -> None:
    """Writes the PNG: the camera panel (the cloud's colours as an image, each box projected
    and labelled, the table hull in green) beside the top-down panel of the table frame.

    Args:
        path: the PNG file.
        xyz: the cloud (height, width, 3) in the sensor frame; height 1 for an unorganized one.
        rgb: its colours or None.
        seg: a sensor-frame segment result of this cloud.
        labels: one label per object (default: the object ids).

    Raises:
        ValueError: seg is not in the sensor frame.
        OSError: the file cannot be written.
    """
    if seg.frame != "sensor":
        raise ValueError("the picture needs a sensor-frame result")
    names = list(labels) if labels is not None else [str(o.id) for o in seg.objects]
    camera = _camera_panel(xyz, rgb, seg, names)
    top = _top_panel(xyz, rgb, seg, names, camera.height)
    write_png(path, np.concatenate([camera.image, top.image], axis=1))
