"""The independent judge of ``sati bench actions``: every action result is checked against the
simulator's true object poses, with the engine's own outcome tolerances (VerifyParams)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from sati.engine.poses import rotation_matrix
from sati.engine.verify_params import VerifyParams


@dataclass(frozen=True)
class TruePose:
    """An object's true centre (m), its yaw (rad) and the tilt of its vertical axis (rad)."""

    x: float
    y: float
    z: float
    yaw: float
    tilt: float


def true_pose(sim: Any, name: str) -> TruePose:
    """Ground truth of one object (the engine never reads it)."""
    (x, y, z), (qx, qy, qz, qw) = sim.object_pose(name)
    yaw = math.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
    up_z = 1 - 2 * (qx * qx + qy * qy)  # world z of the object's z axis
    return TruePose(x, y, z, yaw, math.acos(max(-1.0, min(1.0, up_z))))


def true_name(sim: Any, obj: Any) -> str:
    """The simulated object a perceived one is (nearest true centre in the plane)."""
    return min(sim.object_names(), key=lambda n: math.dist(sim.object_pose(n)[0][:2], obj.position[:2]))


def _yaw_gap(a: float, b: float, period: float) -> float:
    d = (a - b) % period
    return min(d, period - d)


class Judge:
    """Ground-truth verdicts on action outcomes, with the same tolerances as the engine."""

    def __init__(self, sim: Any, params: VerifyParams | None = None, table_z: float = 0.75) -> None:
        self.sim = sim
        self.p = params or VerifyParams()
        self.table_z = table_z

    def _height(self, name: str) -> float:
        return float(self.sim.object_info(name).size[2])

    def upright_on(self, name: str, support_z: float) -> str | None:
        """None when the object stands upright resting at ``support_z``, else why not."""
        pose = true_pose(self.sim, name)
        if pose.tilt > math.radians(15):
            return f"{name} is tilted {math.degrees(pose.tilt):.0f}°"
        if abs(pose.z - (support_z + self._height(name) / 2)) > self.p.upright_height:
            return f"{name} rests {abs(pose.z - support_z - self._height(name) / 2) * 100:.1f} cm off its support"
        return None

    def placed(self, name: str, x: float, y: float, yaw: float | None) -> str | None:
        pose = true_pose(self.sim, name)
        off = math.dist((pose.x, pose.y), (x, y))
        if off > self.p.place_position:
            return f"{name} is {off * 100:.1f} cm from the target"
        info = self.sim.object_info(name)
        if info.size[0] < info.size[1]:
            # The engine's yaw is that of the perceived box, whose x axis is the major side.
            pose = TruePose(pose.x, pose.y, pose.z, pose.yaw + math.pi / 2, pose.tilt)
        period = None if info.shape == "cylinder" else (
            math.pi / 2 if max(info.size[:2]) / max(min(info.size[:2]), 1e-6) < 1.15 else math.pi)
        if yaw is not None and period is not None and _yaw_gap(pose.yaw, yaw, period) > self.p.place_yaw:
            return f"{name} is turned {math.degrees(_yaw_gap(pose.yaw, yaw, period)):.0f}° from the target yaw"
        return self.upright_on(name, self.table_z)

    def stacked(self, name: str, base: str) -> str | None:
        top, under = true_pose(self.sim, name), true_pose(self.sim, base)
        off = math.dist((top.x, top.y), (under.x, under.y))
        if off > self.p.stack_centre:
            return f"{name} is {off * 100:.1f} cm off the centre of {base}"
        base_top = under.z + self._height(base) / 2
        top_of_top = top.z + self._height(name) / 2
        if abs(top_of_top - (base_top + self._height(name))) > self.p.stack_height:
            return f"{name} does not rest on {base}"
        return None

    def pushed(self, name: str, start: tuple[float, float], x: float, y: float,
               tolerance: float | None = None) -> str | None:
        pose = true_pose(self.sim, name)
        u = np.array([x - start[0], y - start[1]])
        wanted = float(np.linalg.norm(u))
        moved = float(np.dot([pose.x - start[0], pose.y - start[1]], u / max(wanted, 1e-9)))
        off = math.dist((pose.x, pose.y), (x, y))
        if moved < self.p.push_fraction * wanted:
            return f"{name} moved {moved * 100:.1f} of {wanted * 100:.1f} cm"
        if off > (self.p.push_target if tolerance is None else tolerance):
            return f"{name} is {off * 100:.1f} cm from the target"
        return self.upright_on(name, self.table_z)

    def held(self, name: str) -> str | None:
        """None when a hand holds the object standing in it as on the table (its axis within
        ``held_tilt`` of the hand's approach axis), else why not."""
        if not self.sim.is_held(name):
            return f"{name} is not in a hand"
        side = next(s for s in ("left", "right") if self.sim.held_object(s) == name)
        hand_z = rotation_matrix(self.sim.link_pose(f"{side}_hand")[1])[:, 2]
        object_z = rotation_matrix(self.sim.object_pose(name)[1])[:, 2]
        tilt = math.acos(min(1.0, abs(float(np.dot(hand_z, object_z)))))
        return None if tilt <= self.p.held_tilt else f"{name} is tilted {math.degrees(tilt):.0f}° in the hand"

    def back(self, name: str, was: TruePose) -> str | None:
        pose = true_pose(self.sim, name)
        off = math.dist((pose.x, pose.y), (was.x, was.y))
        return None if off <= self.p.undo_position else f"{name} is {off * 100:.1f} cm from where it was"
