"""The simulation facade: one pybullet world with the dual-arm robot, table and objects."""

from __future__ import annotations

import threading
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Self

import numpy as np
import pybullet

from sati.sim.camera import OrganizedCloud, render_labels, render_rgbd
from sati.sim.execution import ProgressCallback, TrajectoryRun
from sati.sim.gripper import Attachments, GripperResult
from sati.sim.params import SimParams
from sati.sim.placement import place_objects
from sati.sim.robot import DUAL_PANDA_URDF, SIDES, RobotModel, check_side
from sati.sim.scene import SceneSpec, load_scene
from sati.sim.scene_generator import RANDOM_SCENE, generate_scene
from sati.sim.stepper import ContinueCallback, Stepper
from sati.sim.trajectory import (
    ExecutionResult,
    JointTrajectory,
    TrajectoryLike,
    check_within_limits,
)
from sati.sim.world import ObjectInfo, World

Pose = tuple[tuple[float, float, float], tuple[float, float, float, float]]


class Simulation:
    """A pybullet world: the dual-arm robot, a table and a scene's objects, physics on.

    Every call is serialised by the stepper's lock, so one thread may execute a trajectory
    while another captures images or reads joint states (they interleave step by step).
    The pybullet client id, the lock and the clock live in :attr:`stepper`
    (:class:`~sati.sim.stepper.Stepper`); several simulations can coexist.

    Example::

        with Simulation("default", seed=0) as sim:
            cloud = sim.capture()
            sim.execute(trajectory, stop_event=event, on_progress=print)
    """

    def __init__(
        self,
        scene: str | Path | SceneSpec = "default",
        *,
        seed: int = 0,
        headless: bool = True,
        params: SimParams | None = None,
        urdf: Path = DUAL_PANDA_URDF,
    ) -> None:
        """Builds the world and puts it in the scene's start state (see :meth:`reset`).

        Args:
            scene: a packaged scene name, a path to a scene file, a checked scene, or
                ``"random"``: a scene generated from ``seed`` (see
                :func:`~sati.sim.scene_generator.generate_scene`).
            seed: seed of the object-pose randomisation (or of the generated scene) and of
                the camera noise.
            headless: True runs pybullet DIRECT (no window); False opens the GUI.
            params: settings; defaults documented in :class:`SimParams`.
            urdf: the robot; its SRDF must sit beside it.

        Raises:
            SceneError: the scene file is unusable (the message says why).
            RuntimeError: pybullet cannot connect (e.g. GUI without a display).
        """
        self._generated = isinstance(scene, str) and scene == RANDOM_SCENE
        self.scene = self._scene_for(scene, seed)
        self.params = params or SimParams()
        self.headless = headless
        self.stepper = Stepper(self.params, headless=headless)
        self._lock = self.stepper.lock
        self.seed = seed
        try:
            if not headless:
                self._configure_gui()
            self.robot = RobotModel(self.client, urdf, self_collision=self.params.self_collision)
            self.stepper.drive(self.robot)
            self.world = World(self.client, self.scene)
            self._attachments = Attachments(self.robot, self.params.gripper)
            self.reset(seed)
        except BaseException:
            self.close()
            raise

    # -- lifetime --------------------------------------------------------------------------

    @property
    def client(self) -> int:
        """The pybullet physics client id (for tests that call pybullet directly)."""
        return self.stepper.client

    @property
    def time(self) -> float:
        """Simulated seconds since construction."""
        return self.stepper.time

    def close(self) -> None:
        """Disconnects pybullet; the object is unusable afterwards. Idempotent."""
        self.stepper.close()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def reset(self, seed: int | None = None) -> None:
        """Returns to the scene's start: objects at their seeded poses, arms at ``ready``,
        grippers open, nothing held, then ``settle_time`` of physics.

        Args:
            seed: None reuses the current seed (the same start again); an integer draws new
                object poses (and restarts the camera noise) with that seed; a ``"random"``
                scene is generated anew from it (other objects, other names).

        Raises:
            SceneError: the objects cannot be placed with this seed.
            RuntimeError: a trajectory or gripper motion is running.
        """
        with self._lock:
            if self.stepper.moving:
                raise RuntimeError("cannot reset while a trajectory or gripper motion runs")
            if seed is not None and seed != self.seed and self._generated:
                self._attachments.detach_all()
                self.scene = self._scene_for(RANDOM_SCENE, seed)
                self.world.replace_objects(self.scene)
            if seed is not None:
                self.seed = seed
            self._rng = np.random.default_rng(self.seed)
            self._attachments.detach_all()
            self.world.place(place_objects(self.scene, self.seed))
            start = self.ready_positions()
            for side in SIDES:
                half = self.params.gripper.open_width / 2
                start.update(dict.fromkeys(self.robot.finger_joints(side), half))
            self.robot.reset_positions(start)
            self.stepper.hold_measured(self.joint_names)
            self.stepper.command(start)
            self.stepper.run(self.params.settle_time)

    @staticmethod
    def _scene_for(scene: str | Path | SceneSpec, seed: int) -> SceneSpec:
        if isinstance(scene, SceneSpec):
            return scene
        if isinstance(scene, str) and scene == RANDOM_SCENE:
            return generate_scene(seed)
        return load_scene(scene)

    # -- robot state -----------------------------------------------------------------------

    @property
    def joint_names(self) -> tuple[str, ...]:
        """All movable joints of the robot (both arms' 7 joints and 2 fingers each)."""
        return self.robot.movable_joints

    def joint_positions(self, names: Sequence[str] | None = None) -> np.ndarray:
        """Measured joint positions (rad; m for fingers) of ``names`` (default: all)."""
        with self._lock:
            return self.robot.positions(list(names or self.joint_names))

    def joint_state(self) -> dict[str, float]:
        """Measured position of every movable joint, by name."""
        with self._lock:
            return dict(zip(self.joint_names, self.robot.positions(self.joint_names).tolist()))

    def ready_positions(self, side: str | None = None) -> dict[str, float]:
        """The SRDF ``ready`` state of one arm (``"left"``/``"right"``) or both (None)."""
        sides = SIDES if side is None else (check_side(side),)
        out: dict[str, float] = {}
        for s in sides:
            out.update(self.robot.named_state("ready", f"{s}_arm"))
        return out

    def set_joint_positions(self, values: Mapping[str, float]) -> None:
        """Teleports joints (no physics in between) and holds them there."""
        with self._lock:
            for name in values:
                self.robot.limits(name)  # raises KeyError for unknown or fixed joints
            self.robot.reset_positions(dict(values))
            self.stepper.command(values)

    def link_pose(self, link: str) -> Pose:
        """World pose of a robot link's frame (e.g. ``"left_hand"``, ``"head_camera"``)."""
        with self._lock:
            return self.robot.link_pose(link)

    def camera_pose(self) -> Pose:
        """World pose of the head camera's optical frame (camera-to-world)."""
        return self.link_pose(self.params.camera.link)

    # -- stepping --------------------------------------------------------------------------

    def step(self, n: int = 1) -> None:
        """Advances the physics ``n`` steps, holding every joint at its last command."""
        with self._lock:
            for _ in range(n):
                self.stepper.step()

    def interrupt(self) -> None:
        """Stops the trajectory or gripper motion running now (from any thread); it
        returns status ``"interrupted"``. No effect on motions started later."""
        self.stepper.interrupt()

    def _configure_gui(self) -> None:
        c = self.client
        pybullet.configureDebugVisualizer(pybullet.COV_ENABLE_GUI, 0, physicsClientId=c)
        pybullet.resetDebugVisualizerCamera(
            cameraDistance=2.2, cameraYaw=50.0, cameraPitch=-30.0,
            cameraTargetPosition=(0.4, 0.0, 0.85), physicsClientId=c,
        )  # fmt: skip

    # -- trajectories ----------------------------------------------------------------------

    def execute(
        self,
        trajectory: TrajectoryLike,
        *,
        stop_event: threading.Event | None = None,
        should_continue: ContinueCallback | None = None,
        on_progress: ProgressCallback | None = None,
    ) -> ExecutionResult:
        """Executes a joint trajectory by position control, step by step.

        Joints not in the trajectory hold their last command. Between waypoints the command
        is interpolated linearly (with the segment's velocity as feed-forward). After the
        last waypoint the joints get ``control.settle_timeout`` to come within
        ``control.settle_tolerance``. Before every step the motion stops if ``stop_event``
        is set, ``should_continue()`` returns False or :meth:`interrupt` was called; the
        robot then holds the pose it measured at that step.

        Args:
            trajectory: joint names (J), positions (N, J), times (N) in seconds from 0.
            stop_event: set it from any thread to stop.
            should_continue: called before every step; False stops.
            on_progress: called with the fraction of the duration done (0..1), every
                ``control.progress_interval`` simulated seconds and once at the end.

        Returns:
            The outcome; an interruption is a status, not an exception.

        Raises:
            ValueError: malformed trajectory, unknown or fixed joints, positions outside the
                URDF limits, or a first waypoint farther than ``control.start_tolerance``
                from the measured positions.
            RuntimeError: another trajectory or gripper motion is running (one at a time).
        """
        traj = JointTrajectory.from_any(trajectory)
        limits = {}
        for name in traj.joint_names:
            try:
                lim = self.robot.limits(name)
            except KeyError as err:
                raise ValueError(str(err.args[0])) from None
            limits[name] = (lim.lower, lim.upper)
        check_within_limits(traj, limits)
        with self.stepper.motion():
            self._check_start(traj)
            run = TrajectoryRun(self.stepper, self.robot, traj, stop_event=stop_event,
                                should_continue=should_continue, on_progress=on_progress)  # fmt: skip
            return run.run()

    def _check_start(self, traj: JointTrajectory) -> None:
        with self._lock:
            gap = np.abs(self.robot.positions(traj.joint_names) - traj.positions[0])
        worst = int(np.argmax(gap))
        if gap[worst] > self.params.control.start_tolerance:
            raise ValueError(
                f"trajectory starts {gap[worst]:.3f} from the measured position of "
                f"{traj.joint_names[worst]} (tolerance {self.params.control.start_tolerance}); "
                "plan from the current joint state"
            )

    def move_joints(
        self,
        goal: Mapping[str, float],
        *,
        max_velocity: float = 0.5,
        stop_event: threading.Event | None = None,
        should_continue: ContinueCallback | None = None,
        on_progress: ProgressCallback | None = None,
    ) -> ExecutionResult:
        """Moves joints along a straight line in joint space (no collision checking).

        For tests and scripted set-ups; the engine executes planned trajectories instead.

        Args:
            goal: target position per joint.
            max_velocity: speed of the fastest joint (rad/s).
            stop_event, should_continue, on_progress: as in :meth:`execute`.
        """
        names = list(goal)
        start = self.joint_positions(names)
        traj = JointTrajectory.linear(names, start, [goal[n] for n in names],
                                      max_velocity=max_velocity)  # fmt: skip
        return self.execute(traj, stop_event=stop_event, should_continue=should_continue,
                            on_progress=on_progress)  # fmt: skip

    # -- grippers --------------------------------------------------------------------------

    def close_gripper(
        self, side: str, *, stop_event: threading.Event | None = None
    ) -> GripperResult:
        """Closes ``side``'s fingers until they stall or meet; if both fingers then touch the
        same object it is attached to the hand and counts as held.

        Returns:
            ``status`` ``"holding"`` with ``held`` set, ``"empty"``, or ``"interrupted"``.
        """
        check_side(side)
        with self._lock:
            self._attachments.detach(side)
        with self.stepper.motion():
            status = self._move_fingers(side, 0.0, stop_event)
        with self._lock:
            touching = self._attachments.touching(side, self.world.bodies)
            both = [n for n in touching[0] if n in touching[1]]
            held = None
            if status != "interrupted" and both and self._attachments.side_holding(both[0]) is None:
                held = both[0]
                self._attachments.attach(side, held, self.world.body(held))
                status = "holding"
            elif status != "interrupted":
                status = "empty"
            return GripperResult(status, held, self.gripper_width(side), touching)

    def open_gripper(
        self, side: str, *, width: float | None = None, stop_event: threading.Event | None = None
    ) -> GripperResult:
        """Releases whatever ``side``'s hand holds, then opens the fingers.

        Args:
            width: distance between the fingers (m); default ``gripper.open_width``.
        """
        check_side(side)
        width = self.params.gripper.open_width if width is None else width
        if not 0.0 <= width <= 0.08 + 1e-9:
            raise ValueError(f"gripper width must be within 0 .. 0.08 m, got {width}")
        with self._lock:
            self._attachments.detach(side)
            self._attachments.forget_contacts(side)
        with self.stepper.motion():
            status = self._move_fingers(side, width / 2, stop_event)
        with self._lock:
            touching = self._attachments.touching(side, self.world.bodies)
            return GripperResult(
                "open" if status != "interrupted" else status, None, self.gripper_width(side),
                touching,
            )  # fmt: skip

    def gripper_width(self, side: str) -> float:
        """Measured distance between ``side``'s fingers (m)."""
        with self._lock:
            return float(np.sum(self.robot.positions(self.robot.finger_joints(side))))

    def held_object(self, side: str) -> str | None:
        """Name of the object ``side``'s hand holds, or None (see :meth:`is_held`)."""
        with self._lock:
            name = self._attachments.held(check_side(side))
            return name if name is not None and self.is_held(name) else None

    def is_held(self, name: str) -> bool:
        """True only while ``name`` is attached to a hand and both its fingers touch it."""
        with self._lock:
            self.world.body(name)
            side = self._attachments.side_holding(name)
            if side is None:
                return False
            left, right = self._attachments.touching(side, {name: self.world.body(name)})
            return bool(left and right)

    def _move_fingers(self, side: str, target: float, stop_event) -> str:
        gp, dt = self.params.gripper, self.params.time_step
        joints = self.robot.finger_joints(side)
        wall0, sim0 = time.monotonic(), self.time
        elapsed, still = 0.0, 0
        while elapsed < gp.timeout:
            if self.stepper.should_stop(stop_event):
                self.stepper.hold_measured(joints)
                return "interrupted"
            with self._lock:
                pos = self.robot.positions(joints)
                # Ramp the command at the finger speed so the fingers move, not jump.
                cmd = np.clip(target, pos - gp.speed * dt * 4, pos + gp.speed * dt * 4)
                self.stepper.command(dict(zip(joints, cmd.tolist())))
                self.stepper.step()
                vel = np.abs(self.robot.velocities(joints))
            elapsed += dt
            done = np.all(np.abs(pos - target) < 1e-4)
            still = still + 1 if np.all(vel < gp.stall_velocity) and elapsed > 0.05 else 0
            if done or still >= 10:
                break
            self.stepper.pace(wall0, sim0)
        # Keep squeezing (or holding open) at the final target.
        self.stepper.command(dict.fromkeys(joints, target))
        return "done"

    # -- camera ----------------------------------------------------------------------------

    def capture(self) -> OrganizedCloud:
        """Renders the head camera: a noisy organized cloud (camera optical frame) with its
        camera-to-world pose (see :class:`~sati.sim.camera.OrganizedCloud`)."""
        with self._lock:
            pos, orn = self.camera_pose()
            return render_rgbd(self.client, pos, orn, self.params.camera, self._rng,
                               stamp=self.time)  # fmt: skip

    # -- ground truth (tests and renderer only) --------------------------------------------

    def capture_labels(self) -> tuple[np.ndarray, np.ndarray]:
        """Ground truth seen by the head camera: (body, link) ids per pixel, (H, W) each; see
        :func:`~sati.sim.camera.render_labels`. Object bodies: ``world.bodies``."""
        with self._lock:
            pos, orn = self.camera_pose()
            return render_labels(self.client, pos, orn, self.params.camera)

    def object_names(self) -> list[str]:
        """Names of the scene's objects, in file order."""
        return list(self.world.bodies)

    def object_pose(self, name: str) -> Pose:
        """Ground-truth world pose of an object's centre: (position (m), (x, y, z, w))."""
        with self._lock:
            return self.world.pose(name)

    def object_info(self, name: str) -> ObjectInfo:
        """Ground-truth shape, size (m), colour (RGBA) and mass (kg) of an object."""
        return self.world.info(name)

    def set_object_pose(self, name: str, position, orientation=(0.0, 0.0, 0.0, 1.0)) -> None:
        """Teleports an object (for tests); releases it first if a hand holds it."""
        with self._lock:
            side = self._attachments.side_holding(name)
            if side is not None:
                self._attachments.detach(side)
            self.world.set_pose(name, position, orientation)

    def set_held_pose(self, name: str, position, orientation) -> None:
        """Moves a held object to a new pose and fixes it to the same hand there (for tests: a
        grasp in which the object turned, such as a cylinder that swivelled between the fingers).

        Raises:
            ValueError: no hand holds ``name``.
        """
        with self._lock:
            side = self._attachments.side_holding(name)
            if side is None:
                raise ValueError(f"{name} is not held")
            self._attachments.detach(side)
            self.world.set_pose(name, position, orientation)
            self._attachments.attach(side, name, self.world.body(name))
