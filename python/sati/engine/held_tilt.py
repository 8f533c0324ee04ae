"""Uprightness in the hand: how far a held object has tilted in the grasp, measured from what
the camera sees at the lift pose (never from the simulator's ground truth).

After the lift the hand points straight down over the table and the camera sees the held
object's sides under the fingers (at ``ready`` the hand is out of the camera's view). The cloud
is cropped to a sphere around the tool point that holds the object however it may have turned
about the fingers, the gripper's own points are cut away (the fingers and the palm, from the
Panda hand's geometry in its tool frame), and the rest is expressed in the frame the object
would have if it had not moved in the hand since the grasp. An upright object's points then
stack straight along that frame's z; a tilted one's slide sideways in proportion to their
height: the slope of a least-squares line through them, lateral against height, is the tilt.

When too few points are left, or they span too little height, nothing is claimed: the
measurement returns None and the pick is verified by the gripper alone (logged at debug level).
"""

from __future__ import annotations

import math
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
    """

    finger_half_width: float = 0.0105
    finger_thickness: float = 0.0264
    fingertip_z: float = 0.0088
    palm_z: float = -0.0374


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
        turn_step: the step of the search (rad).
    """

    hand: HandGeometry = HandGeometry()
    hand_margin: float = 0.004
    crop_margin: float = 0.01
    min_points: int = 60
    min_height: float = 0.02
    fit_slack: float = 0.0002
    gap_cap: float = 0.02
    max_turn: float = math.radians(60)
    turn_step: float = math.radians(2)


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
    pivot = (p.hand.fingertip_z - _grasp_depth(t_hand_obj, size)) / 2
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
    rel = tool - pivot
    offset = (pivot - np.asarray(t_hand_obj.position)) @ rot
    turns = np.arange(-p.max_turn, p.max_turn + 1e-9, p.turn_step)
    costs = np.empty(len(turns))
    for i, t in enumerate(turns):
        c, s = math.cos(t), math.sin(t)
        # Undo a turn t about tool y: x = c x' - s z', z = s x' + c z'.
        back = np.column_stack([c * rel[:, 0] - s * rel[:, 2], rel[:, 1], s * rel[:, 0] + c * rel[:, 2]])
        local = back @ rot + offset
        gap = _cylinder_gap(local, half) if round_ else _box_gap(local, half)
        costs[i] = float(np.mean(np.minimum(gap, p.gap_cap)))
    good = np.flatnonzero(costs <= costs.min() + p.fit_slack)
    best = good[np.argmin(np.abs(turns[good]))]
    return float(turns[best]), float(costs[best])


def _box_gap(q: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Each point's distance to the surface of the box of half extents ``half`` (centred)."""
    d = np.abs(q) - half
    outside = np.linalg.norm(np.maximum(d, 0.0), axis=1)
    return np.where(np.all(d <= 0.0, axis=1), -d.max(axis=1), outside)


def _cylinder_gap(q: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Each point's distance to the surface of the upright cylinder inside the box ``half``."""
    radial = np.hypot(q[:, 0], q[:, 1]) - (half[0] + half[1]) / 2
    axial = np.abs(q[:, 2]) - half[2]
    outside = np.hypot(np.maximum(radial, 0.0), np.maximum(axial, 0.0))
    return np.where((radial <= 0.0) & (axial <= 0.0), -np.maximum(radial, axial), outside)


def _grasp_depth(t_hand_obj: Pose, size: tuple[float, float, float]) -> float:
    """How far the object's top is above the tool point at the grasp (m)."""
    return size[2] / 2 - float(t_hand_obj.position[2])  # tool z points down, into the object


def _tool_points(cloud: OrganizedCloud, hand: Pose, t_hand_obj: Pose, size: tuple[float, float, float],
                 p: TiltParams) -> np.ndarray:
    """The frame's points within reach of the held object, in the tool frame (K, 3)."""
    corners = np.array([[sx, sy, sz] for sx in (-0.5, 0.5) for sy in (-0.5, 0.5) for sz in (-0.5, 0.5)]) * size
    in_tool = corners @ rotation_matrix(t_hand_obj.orientation).T + np.asarray(t_hand_obj.position)
    radius = float(np.linalg.norm(in_tool, axis=1).max()) + p.crop_margin
    # The sphere about the tool point, found in the sensor frame (no transform of the whole frame).
    cam_rot = rotation_matrix(cloud.orientation)
    centre = (np.asarray(hand.position) - np.asarray(cloud.position)) @ cam_rot
    xyz = np.asarray(cloud.xyz, dtype=np.float64).reshape(-1, 3)
    d = xyz - centre
    near = xyz[np.einsum("ij,ij->i", d, d) <= radius * radius]  # NaN compares False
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
