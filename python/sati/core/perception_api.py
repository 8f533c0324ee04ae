"""Typed wrappers for the perception op ``segment`` (numpy in, numpy out)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Table:
    """The supporting plane, in the result's frame.

    Attributes:
        coefficients: (a, b, c, d) with a x + b y + c z + d = 0 and (a, b, c) = normal.
        normal: unit normal on the up side of the plane.
        centroid: metres.
        hull: (k, 3) convex hull vertices on the plane, counter-clockwise about normal.
        inlier_count: plane points in the cloud the planes were found in (organized:
            decimated by plane_decimation).
        angle_to_up: radians between normal and up.
        confidence: 1 - runner-up plane's score / this plane's score (1: no other candidate).
    """

    coefficients: np.ndarray
    normal: np.ndarray
    centroid: np.ndarray
    hull: np.ndarray
    inlier_count: int
    angle_to_up: float = 0.0
    confidence: float = 0.0


@dataclass(frozen=True)
class DetectedObject:
    """One object on the table: an oriented box standing on the plane.

    Attributes:
        id: 0..n-1, by decreasing point_count.
        centroid: box centre, metres.
        orientation: quaternion (x, y, z, w); box z = table normal, x = major in-plane axis.
        size: edge lengths along the box's x, y, z, metres.
        point_count: points of the object.
        mean_color: mean (r, g, b) 0..255, or None when the cloud had no colour.
        indices: row-major pixel indices, or None unless requested.
    """

    id: int
    centroid: np.ndarray
    orientation: np.ndarray
    size: np.ndarray
    point_count: int
    mean_color: np.ndarray | None = None
    indices: np.ndarray | None = None


@dataclass(frozen=True)
class Segmentation:
    """The result of :meth:`PerceptionApi.segment`.

    Attributes:
        frame: ``"world"`` when a sensor pose was given, else ``"sensor"``.
        method: ``"organized"`` or ``"unorganized"`` (chosen by the cloud's layout).
        up: unit up in the result's frame, as the plane was judged against.
        up_source: ``"sensor_to_world"``, ``"up"`` or ``"optical_convention"``.
        table: the table.
        objects: the objects, largest first.
        timing_ms: milliseconds per stage (input, decimate, normals, planes, hull, band,
            clustering, boxes) and ``total``, measured in the core.
        raw: the op's result exactly as the core sent it (``sati perceive --json`` prints it).
    """

    frame: str
    table: Table
    objects: tuple[DetectedObject, ...]
    timing_ms: dict[str, float]
    raw: dict[str, Any]
    method: str = "organized"
    up: np.ndarray | None = None
    up_source: str = ""


def _cloud_args(xyz: np.ndarray, rgb: np.ndarray | None) -> dict[str, Any]:
    xyz = np.asarray(xyz)
    if xyz.ndim == 2 and xyz.shape[1] == 3:
        xyz = xyz.reshape(1, -1, 3)  # unorganized: one row
        rgb = None if rgb is None else np.asarray(rgb).reshape(1, -1, 3)
    if xyz.ndim != 3 or xyz.shape[2] != 3:
        raise ValueError(f"xyz must be a (height, width, 3) or (n, 3) array, not {xyz.shape}")
    height, width = xyz.shape[:2]
    cloud: dict[str, Any] = {"width": int(width), "height": int(height),
                             "xyz": np.ascontiguousarray(xyz, dtype="<f4").tobytes()}
    if rgb is not None:
        rgb = np.asarray(rgb)
        if rgb.shape != xyz.shape:
            raise ValueError(f"rgb must have the shape of xyz {xyz.shape}, not {rgb.shape}")
        cloud["rgb"] = np.ascontiguousarray(rgb, dtype=np.uint8).tobytes()
    return cloud


def _pose_args(position: Any, orientation: Any) -> dict[str, list[float]]:
    p = np.asarray(position, dtype=float).ravel()
    q = np.asarray(orientation, dtype=float).ravel()
    if p.shape != (3,) or q.shape != (4,):
        raise ValueError("sensor_to_world needs a position of 3 and an orientation (x, y, z, w) of 4 numbers")
    return {"position": p.tolist(), "orientation": q.tolist()}


def parse_segmentation(result: dict[str, Any]) -> Segmentation:
    """Turns the op's result map into a :class:`Segmentation` (numpy arrays)."""
    t = result["table"]
    table = Table(
        coefficients=np.asarray(t["coefficients"], dtype=float),
        normal=np.asarray(t["normal"], dtype=float),
        centroid=np.asarray(t["centroid"], dtype=float),
        hull=np.asarray(t["hull"], dtype=float).reshape(-1, 3),
        inlier_count=int(t["inlier_count"]),
        angle_to_up=float(t.get("angle_to_up", 0.0)),
        confidence=float(t.get("confidence", 0.0)),
    )
    up = result.get("up", {})
    objects = tuple(
        DetectedObject(
            id=int(o["id"]),
            centroid=np.asarray(o["centroid"], dtype=float),
            orientation=np.asarray(o["orientation"], dtype=float),
            size=np.asarray(o["size"], dtype=float),
            point_count=int(o["point_count"]),
            mean_color=np.asarray(o["mean_color"], dtype=float) if "mean_color" in o else None,
            indices=np.frombuffer(o["indices"], dtype="<u4") if "indices" in o else None,
        )
        for o in result["objects"]
    )
    return Segmentation(frame=str(result["frame"]), table=table, objects=objects,
                        timing_ms={k: float(v) for k, v in result["timing_ms"].items()}, raw=result,
                        method=str(result.get("method", "organized")),
                        up=np.asarray(up["direction"], dtype=float) if "direction" in up else None,
                        up_source=str(up.get("source", "")))


class PerceptionApi:
    """Mixin of :class:`sati.core.Core` for the perception ops."""

    # request() comes from sati.core.client.Transport, which every Core class also inherits.
    request: Any

    def segment(
        self,
        xyz: np.ndarray,
        rgb: np.ndarray | None = None,
        *,
        sensor_position: Any = None,
        sensor_orientation: Any = None,
        params: dict[str, Any] | None = None,
        up: Any = None,
        timeout: float | None = None,
    ) -> Segmentation:
        """Finds the table and the objects on it in one organized cloud (op ``segment``).

        Args:
            xyz: (height, width, 3) float array in the sensor frame, metres; NaN for no
                return. (n, 3) or height 1 is an unorganized cloud (the unorganized path).
            rgb: (height, width, 3) uint8 colours (or (n, 3)), or None.
            sensor_position: the sensor's position in the world (3 numbers, metres); give it
                with sensor_orientation to get world-frame results and the "up" check.
            sensor_orientation: the sensor's orientation in the world, quaternion (x, y, z, w).
            params: pipeline settings (see docs/perception.md), every one optional.
            up: up in the sensor frame (3 numbers) when no sensor pose is given; without
                either the core takes the optical-frame -y.
            timeout: seconds; the client's default when None.

        Returns:
            The table, the objects and per-stage timings.

        Raises:
            ValueError: the arrays have the wrong shapes, or only one of the two pose parts
                is given.
            CoreError: ``no_table`` when no upward-facing support plane is found (the message
                says why); ``invalid_argument``
                for a cloud the core refuses (all NaN, bad sizes, non-unit quaternion, ...).
        """
        args: dict[str, Any] = {"cloud": _cloud_args(xyz, rgb)}
        if (sensor_position is None) != (sensor_orientation is None):
            raise ValueError("give both sensor_position and sensor_orientation, or neither")
        if sensor_position is not None:
            args["sensor_to_world"] = _pose_args(sensor_position, sensor_orientation)
        if up is not None:
            u = np.asarray(up, dtype=float).ravel()
            if u.shape != (3,):
                raise ValueError("up needs 3 numbers")
            args["up"] = u.tolist()
        if params:
            args["params"] = dict(params)
        return parse_segmentation(self.request("segment", args, timeout=timeout))
