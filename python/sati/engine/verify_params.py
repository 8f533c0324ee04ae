"""The tolerances of the engine's outcome checks (sati.engine.verification), which the
benchmark's ground-truth judge (``sati bench actions``) shares."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class VerifyParams:
    """Tolerances of the outcome checks (m, rad).

    Attributes:
        place_position: a placed object's centre within this of the target (in the plane).
        place_yaw: its yaw within this of the target's, where the action controls yaw
            (boxes: modulo a half turn, squarish ones a quarter turn; round ones not checked).
        upright_height: a placed or stacked object's measured height within this of its known
            height (a cylinder lying on its side fails).
        stack_centre: a stacked object's centre within this of the base's (in the plane).
        stack_height: its top within this of the base's top plus its own height.
        push_fraction: a pushed object moved at least this share of the requested distance ...
        push_target: ... and ends within this of the target.
        undo_position: after an undo, every object it touched within this of where it was.
        gripper_open: after a release the fingers are at least the open width less this ...
        release_gap: ... or, when a neighbour stops a finger, this much wider than what they held.
        unheld_radius: after a pick, no object like the picked one may be seen within this of
            where it was (it would still be on the table).
        held_tilt: after a pick, the object seen in the hand at the lift pose turned at most
            this much from how it stood when the fingers closed (a cylinder that swivelled
            between the fingers would be put down on its side); see ``engine/held_tilt.py``.
    """

    place_position: float = 0.02
    place_yaw: float = math.radians(10)
    upright_height: float = 0.01
    stack_centre: float = 0.02
    stack_height: float = 0.015
    push_fraction: float = 0.8
    push_target: float = 0.03
    undo_position: float = 0.02
    gripper_open: float = 0.004
    release_gap: float = 0.015
    unheld_radius: float = 0.02
    held_tilt: float = math.radians(12)
