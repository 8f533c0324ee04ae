"""The head RGB-D camera: pybullet rendering into an organized point cloud."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np
import pybullet

from sati.sim.depth_noise import KinectNoiseParams, apply_kinect_noise


@dataclass(frozen=True)
class CameraParams:
    """Intrinsics and rendering settings of the head camera (defaults: Kinect v1 class).

    Attributes:
        link: the URDF link of the optical frame (z along the view, x right, y down).
        width: image width (pixels).
        height: image height (pixels).
        fov_y: vertical field of view (rad); 45° gives a focal length of 579 px at 480 rows.
        near: near clipping plane (m).
        far: far clipping plane (m).
        noise: the depth noise model.
    """

    link: str = "head_camera"
    width: int = 640
    height: int = 480
    fov_y: float = math.radians(45.0)
    near: float = 0.05
    far: float = 5.0
    noise: KinectNoiseParams = field(default_factory=KinectNoiseParams)

    @property
    def focal_px(self) -> float:
        """Focal length in pixels (square pixels: fx = fy)."""
        return (self.height / 2) / math.tan(self.fov_y / 2)

    @property
    def intrinsics(self) -> tuple[float, float, float, float]:
        """(fx, fy, cx, cy) in pixels; pixel (u, v) has its centre at (u + 0.5, v + 0.5)."""
        f = self.focal_px
        return f, f, self.width / 2, self.height / 2


@dataclass(frozen=True)
class OrganizedCloud:
    """One RGB-D frame as an organized point cloud.

    Attributes:
        xyz: (H, W, 3) float32 points in the camera optical frame (m); NaN where there is no
            return.
        rgb: (H, W, 3) uint8 colours.
        position: camera origin in world frame (m).
        orientation: camera-to-world rotation as a quaternion (x, y, z, w).
        intrinsics: (fx, fy, cx, cy) in pixels.
        frame: name of the optical frame (``"head_camera"``).
        stamp: simulation time of the capture (s).
    """

    xyz: np.ndarray
    rgb: np.ndarray
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]
    intrinsics: tuple[float, float, float, float]
    frame: str
    stamp: float

    @property
    def valid(self) -> np.ndarray:
        """(H, W) bool: pixels with a return."""
        return np.isfinite(self.xyz[..., 2])

    def to_world(self) -> np.ndarray:
        """(H, W, 3) float64 points in world frame (NaN kept)."""
        rot = np.array(pybullet.getMatrixFromQuaternion(self.orientation)).reshape(3, 3)
        return self.xyz.astype(np.float64) @ rot.T + np.asarray(self.position)


@functools.lru_cache(maxsize=4)
def pixel_rays(params: CameraParams) -> np.ndarray:
    """(H, W, 3) unit viewing rays through the pixel centres, camera optical frame (read-only)."""
    fx, fy, cx, cy = params.intrinsics
    u = (np.arange(params.width) + 0.5 - cx) / fx
    v = (np.arange(params.height) + 0.5 - cy) / fy
    uu, vv = np.meshgrid(u, v)
    rays = np.stack([uu, vv, np.ones_like(uu)], axis=-1)
    rays = rays / np.linalg.norm(rays, axis=-1, keepdims=True)
    rays.flags.writeable = False  # cached: shared between captures
    return rays


def render_rgbd(
    client: int,
    position: tuple[float, float, float],
    orientation: tuple[float, float, float, float],
    params: CameraParams,
    rng: np.random.Generator,
    *,
    stamp: float = 0.0,
) -> OrganizedCloud:
    """Renders the scene from an optical frame with pybullet's TinyRenderer (works headless).

    Args:
        client: pybullet physics client id.
        position: camera origin in world frame (m).
        orientation: camera-to-world quaternion (x, y, z, w) of the optical frame.
        params: intrinsics and noise model.
        rng: randomness for the noise.
        stamp: simulation time to record (s).

    Returns:
        The organized cloud, noise applied.
    """
    rgb, depth = _render(client, position, orientation, params)
    rays = pixel_rays(params)
    depth = apply_kinect_noise(depth, rays, params.focal_px, params.noise, rng)
    xyz = rays / rays[..., 2:3] * depth[..., None]
    return OrganizedCloud(
        xyz=xyz.astype(np.float32),
        rgb=rgb,
        position=tuple(float(v) for v in position),
        orientation=tuple(float(v) for v in orientation),
        intrinsics=params.intrinsics,
        frame=params.link,
        stamp=stamp,
    )


def render_labels(
    client: int,
    position: tuple[float, float, float],
    orientation: tuple[float, float, float, float],
    params: CameraParams,
) -> tuple[np.ndarray, np.ndarray]:
    """Ground-truth labels seen from an optical frame (for tests and the renderer only).

    Returns:
        (body, link): two (H, W) int arrays, the pybullet body id and link index (-1 for a
        base) seen at each pixel; body is -1 where nothing is seen.
    """
    seg = _camera_image(client, position, orientation, params, labels=True)[4]
    seg = np.asarray(seg, dtype=np.int64).reshape(params.height, params.width)
    body = np.where(seg >= 0, seg & ((1 << 24) - 1), -1)
    link = np.where(seg >= 0, (seg >> 24) - 1, -1)
    return body, link


def _camera_image(client, position, orientation, params: CameraParams, *, labels: bool):
    rot = np.array(pybullet.getMatrixFromQuaternion(orientation)).reshape(3, 3)
    eye = np.asarray(position, dtype=float)
    view = pybullet.computeViewMatrix(
        cameraEyePosition=eye.tolist(),
        cameraTargetPosition=(eye + rot[:, 2]).tolist(),
        cameraUpVector=(-rot[:, 1]).tolist(),  # image up = -y of the optical frame
        physicsClientId=client,
    )
    proj = pybullet.computeProjectionMatrixFOV(
        fov=math.degrees(params.fov_y),
        aspect=params.width / params.height,
        nearVal=params.near,
        farVal=params.far,
        physicsClientId=client,
    )
    flags = (
        pybullet.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX
        if labels
        else pybullet.ER_NO_SEGMENTATION_MASK
    )
    return pybullet.getCameraImage(
        params.width,
        params.height,
        viewMatrix=view,
        projectionMatrix=proj,
        renderer=pybullet.ER_TINY_RENDERER,
        flags=flags,
        physicsClientId=client,
    )


def _render(client, position, orientation, params: CameraParams):
    """Clean (rgb uint8 (H, W, 3), depth float64 (H, W) along the optical axis, NaN = none)."""
    _, _, rgba, zbuf, _ = _camera_image(client, position, orientation, params, labels=False)
    rgba = np.asarray(rgba, dtype=np.uint8).reshape(params.height, params.width, 4)
    zbuf = np.asarray(zbuf, dtype=np.float64).reshape(params.height, params.width)
    near, far = params.near, params.far
    depth = far * near / (far - (far - near) * zbuf)
    depth[zbuf >= 1.0] = np.nan
    return np.ascontiguousarray(rgba[..., :3]), depth
