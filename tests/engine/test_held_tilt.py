"""The tilt-in-the-hand measurement on synthetic camera frames: the surface of a held box or
cylinder, seen from one side, with the fingers and the palm in the frame, turned by known
angles about the line between the fingers. The engine-level checks (a staged swivel in the
simulation, normal picks) are in test_verification.py."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from sati.engine.held_tilt import HandGeometry, measure_tilt
from sati.engine.poses import Pose, rotation_matrix
from sati.engine.verify_params import VerifyParams

#: The hand points straight down over the table at the lift pose; the camera looks at it from
#: above and behind, as the head camera does.
HAND = Pose.from_xyz_rpy(0.55, 0.1, 0.98, math.pi, 0.0, 0.3)
CAMERA_AT = np.array([-0.1, 0.0, 1.55])


@dataclass(frozen=True)
class Frame:
    """An organized cloud as the Camera interface gives it (one column of points)."""

    xyz: np.ndarray
    rgb: np.ndarray
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]

    def to_world(self) -> np.ndarray:
        return self.xyz @ rotation_matrix(self.orientation).T + np.asarray(self.position)


def surface(size: tuple[float, float, float], round_: bool, rng: np.random.Generator, n: int = 6000):
    """Points and outward normals on the surface of a box or an upright cylinder (object frame)."""
    sx, sy, sz = size
    if round_:
        r = (sx + sy) / 4
        phi, z = rng.uniform(0, 2 * math.pi, n), rng.uniform(-sz / 2, sz / 2, n)
        side = np.column_stack([r * np.cos(phi), r * np.sin(phi), z])
        side_n = np.column_stack([np.cos(phi), np.sin(phi), np.zeros(n)])
        rho, a = r * np.sqrt(rng.uniform(0, 1, n // 4)), rng.uniform(0, 2 * math.pi, n // 4)
        top = np.column_stack([rho * np.cos(a), rho * np.sin(a), np.full(n // 4, sz / 2)])
        return np.vstack([side, top]), np.vstack([side_n, np.tile([0, 0, 1.0], (n // 4, 1))])
    half = np.array(size) / 2
    pts, normals = [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            p = rng.uniform(-half, half, (n // 6, 3))
            p[:, axis] = sign * half[axis]
            nrm = np.zeros((n // 6, 3))
            nrm[:, axis] = sign
            pts.append(p)
            normals.append(nrm)
    return np.vstack(pts), np.vstack(normals)


def frame_of(size: tuple[float, float, float], round_: bool, depth: float, turn_deg: float,
             width: float, seed: int = 0, noise: float = 0.0015, with_object: bool = True) -> tuple[Frame, Pose]:
    """A camera frame of an object held ``depth`` below its top, turned by ``turn_deg`` about
    the tool y axis through the tool point, with the fingers and the palm; and T_hand_obj at
    the grasp."""
    rng = np.random.default_rng(seed)
    t_hand_obj = Pose((0.0, 0.0, size[2] / 2 - depth), Pose.from_xyz_rpy(0, 0, 0, math.pi, 0, 0).orientation)
    half = math.radians(turn_deg) / 2
    now = Pose((0.0, 0.0, 0.0), (0.0, math.sin(half), 0.0, math.cos(half))) * t_hand_obj
    pts, normals = surface(size, round_, rng)
    to_world = HAND * now
    world = pts @ rotation_matrix(to_world.orientation).T + np.asarray(to_world.position)
    world_n = normals @ rotation_matrix(to_world.orientation).T
    seen = (np.einsum("ij,ij->i", world_n, CAMERA_AT - world) > 0) & with_object  # the side facing the camera
    g = HandGeometry()
    fingers = []
    for sign in (-1.0, 1.0):  # the outer faces of the fingers, in the tool frame
        f = rng.uniform([-g.finger_half_width, 0, -0.045], [g.finger_half_width, g.finger_thickness, g.fingertip_z],
                        (800, 3))
        f[:, 1] = sign * (width / 2 + f[:, 1])
        fingers.append(f)
    palm = rng.uniform([-0.03, -0.1, -0.1], [0.03, 0.1, g.palm_z], (1500, 3))
    hand_pts = np.vstack(fingers + [palm]) @ rotation_matrix(HAND.orientation).T + np.asarray(HAND.position)
    cloud_world = np.vstack([world[seen], hand_pts])
    cloud_world += rng.normal(0, noise, cloud_world.shape)
    cam = Pose(tuple(CAMERA_AT), Pose.from_xyz_rpy(0, 0, 0, -2.3, 0, -math.pi / 2).orientation)
    sensor = (cloud_world - CAMERA_AT) @ rotation_matrix(cam.orientation)
    xyz = np.vstack([sensor, np.full((50, 3), np.nan)]).astype(np.float32)[:, None, :]
    return Frame(xyz, np.zeros(xyz.shape, np.uint8), cam.position, cam.orientation), t_hand_obj


KINDS = {
    "cylinder": ((0.05, 0.05, 0.10), True, 0.04),
    "box": ((0.10, 0.055, 0.06), False, 0.02),
    "stick": ((0.24, 0.035, 0.035), False, 0.013),
    "cube": ((0.05, 0.05, 0.05), False, 0.02),
}


@pytest.mark.parametrize("kind", sorted(KINDS))
@pytest.mark.parametrize("turn", [0.0, 20.0, -35.0, 40.0])
def test_the_measured_tilt_follows_the_turn_in_the_hand(kind: str, turn: float) -> None:
    size, round_, depth = KINDS[kind]
    frame, t_hand_obj = frame_of(size, round_, depth, turn, width=size[1])
    dut = measure_tilt(frame, HAND, t_hand_obj, size, size[1], round_=round_)
    assert dut is not None, "enough of the object is in the frame to judge"
    # Within 8° (the smallest turn that fits as well is taken: it errs low, never high) ...
    assert abs(math.degrees(dut.tilt) - abs(turn)) <= 8.0, (kind, turn, math.degrees(dut.turn))
    # ... and on the right side of the engine's tolerance.
    assert (dut.tilt > VerifyParams().held_tilt) == (abs(turn) >= 20), (kind, turn, math.degrees(dut.turn))
    # The object as it hangs now: its axis turned by the measured angle.
    axis = rotation_matrix(dut.in_hand(t_hand_obj).orientation)[:, 2]
    assert abs(math.degrees(math.acos(min(1.0, abs(float(axis[2]))))) - math.degrees(dut.tilt)) < 0.5


def test_the_gripper_alone_is_not_judged() -> None:
    size, round_, depth = KINDS["cylinder"]
    frame, t_hand_obj = frame_of(size, round_, depth, 0.0, width=size[1], with_object=False)
    assert measure_tilt(frame, HAND, t_hand_obj, size, size[1], round_=True) is None


def test_nothing_in_the_frame_is_not_judged() -> None:
    size, round_, depth = KINDS["box"]
    frame, t_hand_obj = frame_of(size, round_, depth, 30.0, width=size[1])
    far = Pose((HAND.position[0] + 1.0, HAND.position[1], HAND.position[2]), HAND.orientation)
    assert measure_tilt(frame, far, t_hand_obj, size, size[1]) is None
