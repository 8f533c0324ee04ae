"""Settings of the engine, with their defaults and units."""

from __future__ import annotations

from dataclasses import dataclass, field

from sati.engine.clutter import ClutterParams
from sati.engine.offsets import MotionParams
from sati.engine.verify_params import VerifyParams
from sati.engine.world_model import AssociationParams


@dataclass(frozen=True)
class RetryParams:
    """The paper's recovery from planning failures: disturb the goal and plan again.

    Attributes:
        attempts: planning attempts per motion, the first one undisturbed.
        position: largest disturbance of the goal position, per axis (m).
        yaw: largest disturbance of the goal's rotation about the vertical (rad).
    """

    attempts: int = 4
    position: float = 0.01
    yaw: float = 0.10


@dataclass(frozen=True)
class EngineParams:
    """Everything the engine can be tuned by.

    Attributes:
        motion: approach, lift and push distances, grasp limits.
        retry: disturbance retries when planning fails.
        association: matching of detections to known objects.
        verify: tolerances of the outcome checks after every action.
        clutter: the point-cloud obstacle built from what perception did not segment.
        plan_timeout: time limit of one joint-space plan (s).
        min_cartesian_fraction: a straight-line motion that achieves less than this fraction
            of its path counts as failed.
        place_margin: smallest distance from a placed object's footprint to another object's (m).
        table_margin: smallest distance from a target to the table edge (m).
        padding: extra size of the perceived boxes in the planning scene (m).
    """

    motion: MotionParams = field(default_factory=MotionParams)
    retry: RetryParams = field(default_factory=RetryParams)
    association: AssociationParams = field(default_factory=AssociationParams)
    verify: VerifyParams = field(default_factory=VerifyParams)
    clutter: ClutterParams = field(default_factory=ClutterParams)
    plan_timeout: float = 2.0
    min_cartesian_fraction: float = 0.97
    place_margin: float = 0.01
    table_margin: float = 0.03
    padding: float = 0.01
