"""Kinect-like corruption of a clean depth image: axial noise, disparity quantisation and
missing returns at grazing angles and out of range.

The axial noise follows Nguyen, Izadi and Lovell (3DIMPVT 2012) for the Kinect v1:
sigma(z) = 0.0012 + 0.0019 (z - 0.4)^2 metres. Depth is then quantised the way a structured-
light sensor quantises it, in steps of disparity (1/8 pixel), so the step grows as z^2
(≈ 4 mm at 1.2 m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class KinectNoiseParams:
    """Settings of :func:`apply_kinect_noise` (defaults: a Kinect v1).

    Attributes:
        enabled: false returns the clean depth (still with out-of-range returns removed).
        sigma_base: axial noise at ``sigma_offset`` (m).
        sigma_quadratic: growth of the axial noise with (z - sigma_offset)^2 (1/m).
        sigma_offset: depth of least noise (m).
        baseline: projector-camera baseline used for disparity quantisation (m).
        disparity_step: disparity resolution in pixels; 0 disables quantisation.
        grazing_start: incidence angle (between the view ray and the surface normal) where
            returns start to go missing (rad).
        grazing_end: incidence angle beyond which every return is missing (rad).
        dropout: fraction of returns missing at random anywhere.
        min_range: nearer than this there is no return (m).
        max_range: farther than this there is no return (m).
    """

    enabled: bool = True
    sigma_base: float = 0.0012
    sigma_quadratic: float = 0.0019
    sigma_offset: float = 0.4
    baseline: float = 0.075
    disparity_step: float = 0.125
    grazing_start: float = math.radians(72.0)
    grazing_end: float = math.radians(84.0)
    dropout: float = 0.002
    min_range: float = 0.4
    max_range: float = 4.0


def axial_sigma(z: np.ndarray, params: KinectNoiseParams) -> np.ndarray:
    """Standard deviation of the depth noise (m) at depth ``z`` (m)."""
    return params.sigma_base + params.sigma_quadratic * (z - params.sigma_offset) ** 2


def apply_kinect_noise(
    depth: np.ndarray,
    rays: np.ndarray,
    focal_px: float,
    params: KinectNoiseParams,
    rng: np.random.Generator,
) -> np.ndarray:
    """Corrupts a clean depth image like a Kinect v1.

    Args:
        depth: (H, W) clean depth along the optical axis (m), NaN where nothing was hit.
        rays: (H, W, 3) unit viewing rays in the camera optical frame.
        focal_px: focal length (pixels), for disparity quantisation.
        params: the noise model.
        rng: the source of randomness (seed it for repeatable images).

    Returns:
        (H, W) float64 depth (m) with NaN for missing returns.
    """
    z = np.array(depth, dtype=np.float64)
    missing = ~np.isfinite(z) | (z < params.min_range) | (z > params.max_range)
    if params.enabled:
        incidence = _incidence_angles(z, rays)
        span = max(params.grazing_end - params.grazing_start, 1e-9)
        p_drop = np.clip((incidence - params.grazing_start) / span, 0.0, 1.0)
        p_drop = np.maximum(p_drop, params.dropout)
        missing |= rng.random(z.shape) < np.nan_to_num(p_drop, nan=1.0)
        z = z + rng.standard_normal(z.shape) * axial_sigma(np.nan_to_num(z), params)
        if params.disparity_step > 0:
            fb = focal_px * params.baseline
            with np.errstate(divide="ignore", invalid="ignore"):
                disparity = np.round(fb / z / params.disparity_step) * params.disparity_step
                z = fb / disparity
    z[missing] = np.nan
    return z


def _incidence_angles(z: np.ndarray, rays: np.ndarray) -> np.ndarray:
    """Angle between each pixel's viewing ray and the surface normal estimated from the
    clean depth (central differences); pi/2 where the normal is undefined (edges, holes)."""
    points = rays / rays[..., 2:3] * z[..., None]
    du = np.full_like(points, np.nan)
    dv = np.full_like(points, np.nan)
    du[:, 1:-1] = points[:, 2:] - points[:, :-2]
    dv[1:-1, :] = points[2:, :] - points[:-2, :]
    normal = np.cross(du, dv)
    norm = np.linalg.norm(normal, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos_inc = np.abs(np.einsum("hwk,hwk->hw", normal, rays)) / norm
    angle = np.arccos(np.clip(cos_inc, 0.0, 1.0))
    return np.where(np.isfinite(angle), angle, math.pi / 2)
