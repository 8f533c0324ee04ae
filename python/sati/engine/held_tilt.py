"""Uprightness in the hand: how far a held object has tilted in the grasp, measured from what
the camera sees at the lift pose (never from the simulator's ground truth).

After the lift the hand points straight down over the table and the camera sees the held
object's sides under the fingers (at ``ready`` the hand is out of the camera's view). The cloud
is cropped to a sphere around the tool point that holds the object however it may have turned
about the fingers, and the gripper's own points are cut away (the fingers and the palm, from the
Panda hand's geometry in its tool frame). The rest is fitted to the object's surface (its box,
or its cylinder when round) as it was in the hand at the grasp, turned about the line between
the finger pads and shifted to fit; the smallest turn that fits about as well as the best one
is the measured tilt.

When too few points are left, or they span too little height, nothing is claimed: the
measurement returns None and the pick is verified by the gripper alone (logged at debug level).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sati.engine.interfaces import OrganizedCloud
from sati.engine.poses import Pose, rotation_matrix


@dataclass(frozen=True)
class HandGeometry:
    """The parts of the Panda hand the camera may see around a held object, in the tool frame
    (origin between the fingertips, z along the approach, the fingers closing along y), from the
    robot description's finger and hand meshes (m).

    Attributes:
        finger_half_width: half a finger's extent across the closing direction (tool x).
        finger_thickness: a finger's extent outwards from its inner pad (tool y).
        fingertip_z: how far the fingertips reach beyond the tool point along z.
        palm_z: the hand body's underside (everything at smaller z is the hand or the arm).
        pad_length: the length of the fingertip pads that hold an object, from the tips back;
            the tool point is at their middle.
    """

    finger_half_width: float = 0.0105
    finger_thickness: float = 0.0264
    fingertip_z: float = 0.0088
    palm_z: float = -0.0374
    pad_length: float = 0.02


@dataclass(frozen=True)
class TiltParams:
    """How the tilt in the hand is measured (m).

    Attributes:
        hand: the gripper's geometry, cut out of the cloud.
        hand_margin: the gripper's parts are cut this much larger (depth noise, calibration).
        crop_margin: the sphere holding the object reaches this beyond its farthest corner.
        min_points: fewer object points than this: not judged.
        min_height: object points spanning less than this along its axis: not judged.
        fit_slack: turns whose points lie on the object's surface within this (mean, m) of
            the best fitting turn fit as well; the smallest of them is taken (no tilt is
            claimed that the points do not demand).
        gap_cap: a point's distance to the surface counts at most this much (a stray return
            or a point of something else does not decide the fit) (m).
        max_turn: the largest turn searched for, each way (rad).
        coarse_step: the step of the first search, over all turns (rad) ...
        turn_step: ... and of the second, about the best of the first (rad).
        max_fit_points: the fit uses an even subset of at most about this many points.
        shift_steps: for each turn, the object is shifted this many times towards the points
            (it may have slid, or turned about another point of the pads).
        max_shift: the largest such shift per step (m).
    """

    hand: HandGeometry = HandGeometry()
    hand_margin: float = 0.004
    crop_margin: float = 0.01
    min_points: int = 60
    min_height: float = 0.02
    fit_slack: float = 0.0002
    gap_cap: float = 0.02
    max_turn: float = math.radians(60)
    coarse_step: float = math.radians(6)
    turn_step: float = math.radians(1)
    max_fit_points: int = 300
    shift_steps: int = 2
    max_shift: float = 0.02


@dataclass(frozen=True)
class TiltMeasurement:
    """The measured tilt of a held object and what it rests on.

    Attributes:
        turn: the object's turn about the line between the finger pads since the grasp (rad,
            signed, about the tool y axis).
        pivot: where that line crosses the tool z axis (tool frame, m).
        points: the object's points it was fitted to.
        height: their span along the object's axis (m).
        gap: their mean distance to the object's surface, turned back by ``turn`` (m).
    """

    turn: float
    pivot: float
    points: int
    height: float
    gap: float

    @property
    def tilt(self) -> float:
        """The angle between the object's axis now and at the grasp (rad, >= 0)."""
        return abs(self.turn)

    def in_hand(self, t_hand_obj: Pose) -> Pose:
        """The object's pose in the tool frame now: ``t_hand_obj`` turned as measured."""
        half = self.turn / 2
        turn = Pose((0.0, 0.0, self.pivot), (0.0, math.sin(half), 0.0, math.cos(half)))
        return turn * Pose((0.0, 0.0, -self.pivot)) * t_hand_obj


def measure_tilt(cloud: OrganizedCloud, hand: Pose, t_hand_obj: Pose, size: tuple[float, float, float],
                 gripper_width: float, *, round_: bool = False,
                 params: TiltParams | None = None) -> TiltMeasurement | None:
    """The tilt of the object held at ``t_hand_obj`` in a hand at ``hand``, from one camera frame.

    Args:
        cloud: the camera frame (sensor-frame points and the sensor's world pose).
        hand: the measured tool frame pose (world frame).
        t_hand_obj: the object's pose in the tool frame at the grasp (its box centre).
        size: the object's box extents (m), as perceived before the pick.
        gripper_width: the measured distance between the fingers (m).
        round_: the object is a cylinder standing on its base (else a box).
        params: the measuring settings.

    Returns:
        The measurement, or None when too little of the object is seen to judge.
    """
    p = params or TiltParams()
    tool = _tool_points(cloud, hand, t_hand_obj, size, p)
    tool = tool[~_gripper(tool, gripper_width, p)]
    if len(tool) < p.min_points:
        return None
    # In the frame the object had at the grasp: an upright object's points stack along z.
    local = (tool - np.asarray(t_hand_obj.position)) @ rotation_matrix(t_hand_obj.orientation)
    height = float(np.percentile(local[:, 2], 95) - np.percentile(local[:, 2], 5))
    if height < p.min_height:
        return None
    # The object turns about the middle of the part of the pads that touches it.
    g = p.hand
    pivot = (g.fingertip_z + max(g.fingertip_z - g.pad_length, -_grasp_depth(t_hand_obj, size))) / 2
    turn, gap = _best_turn(tool, t_hand_obj, size, round_, pivot, p)
    return TiltMeasurement(turn, pivot, len(tool), height, gap)


def _best_turn(tool: np.ndarray, t_hand_obj: Pose, size: tuple[float, float, float], round_: bool,
               pivot_z: float, p: TiltParams) -> tuple[float, float]:
    """The turn about the line between the finger pads (tool y) that puts the points best on the
    object's surface (its box, or its cylinder when round) where it was at the grasp: the
    smallest turn whose mean distance to that surface is within ``fit_slack`` of the least;
    and that mean distance (m)."""
    pivot = np.array([0.0, 0.0, pivot_z])
    rot = rotation_matrix(t_hand_obj.orientation)
    half = np.asarray(size, dtype=float) / 2
    rel = tool[:: max(1, len(tool) // p.max_fit_points)] - pivot  # an even subset: the fit's cost is bounded
    offset = (pivot - np.asarray(t_hand_obj.position)) @ rot
    surface = _cylinder_offsets if round_ else _box_offsets

    def fit(turns: np.ndarray) -> float:
        """The best-fitting turn of ``turns``: the smallest within ``fit_slack`` of the least cost."""
        costs = _fit_costs(rel, turns, rot, offset, half, surface, p)
        good = np.flatnonzero(costs <= costs.min() + p.fit_slack)
        return float(turns[good[np.argmin(np.abs(turns[good]))]])

    coarse = fit(np.arange(-p.max_turn, p.max_turn + 1e-9, p.coarse_step))
    best = fit(coarse + np.arange(-p.coarse_step, p.coarse_step + 1e-9, p.turn_step))
    return best, float(_fit_costs(rel, np.array([best]), rot, offset, half, surface, p)[0])


def _fit_costs(rel: np.ndarray, turns: np.ndarray, rot: np.ndarray, offset: np.ndarray, half: np.ndarray,
               surface: Callable[[np.ndarray, np.ndarray], np.ndarray], p: TiltParams) -> np.ndarray:
    """For each turn: the mean distance (capped) of the points, turned back and shifted to fit,
    to the object's surface (m)."""
    c, s = np.cos(turns)[:, None], np.sin(turns)[:, None]
    # Every turn t at once, undone about tool y: x = c x' - s z', z = s x' + c z'; (T, N, 3).
    back = np.stack([c * rel[:, 0] - s * rel[:, 2], np.broadcast_to(rel[:, 1], (len(turns), len(rel))),
                     s * rel[:, 0] + c * rel[:, 2]], axis=-1)
    local = back @ rot + offset
    across = rot[1]  # the closing direction (tool y) in the object's frame
    for _ in range(p.shift_steps):
        # The object may also have slid in the hand, or turned about another point of the pads:
        # shift it towards the points by their mean offset (not across the fingers).
        near = surface(local, half)
        close = (np.linalg.norm(near, axis=-1) < p.gap_cap)[..., None]
        shift = (near * close).sum(axis=1) / np.maximum(close.sum(axis=1), 1)
        shift -= np.outer(shift @ across, across)
        local = local - np.clip(shift, -p.max_shift, p.max_shift)[:, None, :]
    return np.minimum(np.linalg.norm(surface(local, half), axis=-1), p.gap_cap).mean(axis=1)


def _box_offsets(q: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Each point's offset from the nearest point of the surface of the box ``half`` (centred);
    ``q`` is (..., 3)."""
    inside = np.all(np.abs(q) <= half, axis=-1, keepdims=True)
    room = half - np.abs(q)
    nearest = np.arange(3) == np.argmin(room, axis=-1)[..., None]  # inside: to the nearest face
    face = np.where(nearest, -room * np.sign(q), 0.0)
    return np.where(inside, face, q - np.clip(q, -half, half))


def _cylinder_offsets(q: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Each point's offset from the nearest point of the surface of the upright cylinder inside
    the box ``half``; ``q`` is (..., 3)."""
    rho = np.hypot(q[..., 0], q[..., 1])
    outward = q[..., :2] / np.maximum(rho, 1e-9)[..., None]
    side = rho - (half[0] + half[1]) / 2  # > 0 outside the mantle
    end = np.abs(q[..., 2]) - half[2]     # > 0 beyond a flat end
    inside = (side <= 0) & (end <= 0)
    to_side = side >= end  # inside: the mantle is nearer than an end
    dr = np.where(inside, np.where(to_side, side, 0.0), np.maximum(side, 0.0))
    dz = np.where(inside, np.where(to_side, 0.0, end), np.maximum(end, 0.0)) * np.sign(q[..., 2])
    return np.concatenate([outward * dr[..., None], dz[..., None]], axis=-1)


def _grasp_depth(t_hand_obj: Pose, size: tuple[float, float, float]) -> float:
    """How far the object's top is above the tool point at the grasp (m)."""
    return size[2] / 2 - float(t_hand_obj.position[2])  # tool z points down, into the object


def _tool_points(cloud: OrganizedCloud, hand: Pose, t_hand_obj: Pose, size: tuple[float, float, float],
                 p: TiltParams) -> np.ndarray:
    """The frame's points within reach of the held object, in the tool frame (K, 3)."""
    corners = np.array([[sx, sy, sz] for sx in (-0.5, 0.5) for sy in (-0.5, 0.5) for sz in (-0.5, 0.5)]) * size
    in_tool = corners @ rotation_matrix(t_hand_obj.orientation).T + np.asarray(t_hand_obj.position)
    radius = float(np.linalg.norm(in_tool, axis=1).max()) + p.crop_margin
    # The sphere about the tool point, found in the sensor frame (no transform of the whole
    # frame), first within its bounding box along the optical axis (a cheap cut of most pixels).
    cam_rot = rotation_matrix(cloud.orientation)
    centre = (np.asarray(hand.position) - np.asarray(cloud.position)) @ cam_rot
    xyz = np.asarray(cloud.xyz).reshape(-1, 3)
    depth = xyz[:, 2]
    slab = xyz[(depth >= centre[2] - radius) & (depth <= centre[2] + radius)].astype(np.float64)  # NaN drops out
    d = slab - centre
    near = slab[np.einsum("ij,ij->i", d, d) <= radius * radius]
    world = near @ cam_rot.T + np.asarray(cloud.position)
    return (world - np.asarray(hand.position)) @ rotation_matrix(hand.orientation)


def _gripper(tool: np.ndarray, width: float, p: TiltParams) -> np.ndarray:
    """Which tool-frame points are the hand's own: the palm side of the hand, or a finger."""
    g, m = p.hand, p.hand_margin
    palm = tool[:, 2] <= g.palm_z + m
    finger = ((np.abs(tool[:, 0]) <= g.finger_half_width + m)
              & (np.abs(tool[:, 1]) >= width / 2 - m)
              & (np.abs(tool[:, 1]) <= width / 2 + g.finger_thickness + m)
              & (tool[:, 2] <= g.fingertip_z + m))
    return palm | finger
