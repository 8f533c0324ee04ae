"""The pybullet simulation: the dual-arm robot at a table with graspable objects, physics on,
a noisy head RGB-D camera, and interruptible trajectory execution.

Start with :class:`Simulation`; the settings are in :class:`SimParams` and the scene files in
``sati/scenes/`` (format: ``docs/simulation.md``); ``Simulation("random", seed=N)`` generates
a scene (:func:`generate_scene`).
"""

from sati.sim.camera import CameraParams, OrganizedCloud
from sati.sim.depth_noise import KinectNoiseParams
from sati.sim.grasp_clearance import GraspClearance
from sati.sim.gripper import GripperParams, GripperResult
from sati.sim.params import ControlParams, SimParams
from sati.sim.reach import ReachParams, arms_reaching
from sati.sim.robot import DUAL_PANDA_URDF, ROBOTS_DIR, JointLimits, RobotModel
from sati.sim.scene import (
    ObjectSpec,
    RandomiseSpec,
    SceneError,
    SceneSpec,
    TableSpec,
    available_scenes,
    load_scene,
    parse_scene,
)
from sati.sim.scene_generator import RANDOM_SCENE, GeneratorParams, generate_scene
from sati.sim.simulation import Simulation
from sati.sim.trajectory import ExecutionResult, JointTrajectory, TrajectoryLike
from sati.sim.world import ObjectInfo

__all__ = [
    "DUAL_PANDA_URDF",
    "RANDOM_SCENE",
    "ROBOTS_DIR",
    "CameraParams",
    "ControlParams",
    "ExecutionResult",
    "GeneratorParams",
    "GraspClearance",
    "GripperParams",
    "GripperResult",
    "JointLimits",
    "JointTrajectory",
    "KinectNoiseParams",
    "ObjectInfo",
    "ObjectSpec",
    "OrganizedCloud",
    "RandomiseSpec",
    "ReachParams",
    "RobotModel",
    "SceneError",
    "SceneSpec",
    "SimParams",
    "Simulation",
    "TableSpec",
    "TrajectoryLike",
    "arms_reaching",
    "available_scenes",
    "generate_scene",
    "load_scene",
    "parse_scene",
]
