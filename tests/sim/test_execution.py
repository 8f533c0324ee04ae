"""Trajectory execution: tracking, progress, interruption at any step, joint-state readout,
refusal of malformed trajectories, and reset."""

from __future__ import annotations

import itertools
import threading

import numpy as np
import pytest

from sati.core.planning_api import Trajectory
from sati.sim import JointTrajectory, Simulation

LEFT = tuple(f"left_panda_joint{i}" for i in range(1, 8))


def _reach_out(sim: Simulation, duration: float = 2.0) -> JointTrajectory:
    """Left arm from its current pose to a forward pose over the table, in 2 s."""
    start = sim.joint_positions(LEFT)
    goal = np.array([0.0, 0.3, 0.0, -1.8, 0.0, 2.1, 0.785])
    s = np.linspace(0.0, 1.0, 30)
    positions = start + (goal - start) * (3 * s**2 - 2 * s**3)[:, None]  # smooth ends
    return JointTrajectory(LEFT, positions, s * duration)


def test_trajectory_is_followed_to_its_end(sim: Simulation):
    sim.reset()
    traj = _reach_out(sim)
    progress: list[float] = []
    t0 = sim.time

    result = sim.execute(traj, on_progress=progress.append)

    assert result.ok and result.progress == 1.0
    np.testing.assert_allclose(sim.joint_positions(LEFT), traj.positions[-1], atol=0.005)
    assert result.max_tracking_error < 0.05  # rad, while moving
    assert 2.0 <= sim.time - t0 <= 3.0 and result.sim_time == pytest.approx(sim.time - t0)
    assert progress[0] < 0.1 and progress[-1] == 1.0
    assert all(b >= a for a, b in itertools.pairwise(progress))
    state = sim.joint_state()
    assert set(state) == set(sim.joint_names) and len(state) == 18
    assert state["left_panda_joint4"] == pytest.approx(-1.8, abs=0.005)
    # The right arm, not in the trajectory, held still at ready.
    ready = sim.ready_positions("right")
    for name, value in ready.items():
        assert state[name] == pytest.approx(value, abs=0.005), name


def test_planner_trajectory_value_executes_as_is(sim: Simulation):
    sim.reset()
    ours = _reach_out(sim)
    # The planner's value (sati.core), with a repeated timestamp as time parametrisation
    # may produce at a rest.
    positions = np.vstack([ours.positions[:1], ours.positions])
    times = np.concatenate([[0.0], ours.times])
    result = sim.execute(Trajectory(LEFT, positions, times))
    assert result.ok
    np.testing.assert_allclose(sim.joint_positions(LEFT), ours.positions[-1], atol=0.005)
    single = sim.execute(Trajectory(LEFT, ours.positions[-1:], [0.0]))
    assert single.ok and single.progress == 1.0


def test_headless_runs_faster_than_real_time(sim: Simulation):
    sim.reset()
    result = sim.execute(_reach_out(sim, duration=2.0))
    assert result.ok
    assert result.wall_time < result.sim_time


def _assert_holds_still(sim: Simulation, result) -> None:
    held = np.array([result.final_positions[j] for j in LEFT])
    sim.step(240)  # 1 s more of physics
    np.testing.assert_allclose(sim.joint_positions(LEFT), held, atol=0.01)


def test_callback_returning_false_stops_at_that_step_and_holds(sim: Simulation):
    sim.reset()
    traj = _reach_out(sim)
    calls = {"n": 0}

    def keep_going() -> bool:
        calls["n"] += 1
        return calls["n"] <= 240  # stop before step 241: half way through 2 s at 240 Hz

    result = sim.execute(traj, should_continue=keep_going)

    assert result.status == "interrupted" and not result.ok
    assert result.progress == pytest.approx(0.5, abs=0.01)
    assert calls["n"] == 241
    q_half, _ = traj.sample(1.0)
    np.testing.assert_allclose(sim.joint_positions(LEFT), q_half, atol=0.05)
    _assert_holds_still(sim, result)


def test_stop_event_set_from_progress_stops_motion(sim: Simulation):
    sim.reset()
    stop = threading.Event()

    def on_progress(fraction: float) -> None:
        if fraction >= 0.3:
            stop.set()

    result = sim.execute(_reach_out(sim), stop_event=stop, on_progress=on_progress)

    assert result.status == "interrupted"
    assert 0.3 <= result.progress < 0.4
    _assert_holds_still(sim, result)


def test_interrupt_from_another_thread(sim: Simulation):
    sim.reset()
    started = threading.Event()
    proceed = threading.Event()

    def hold_first_report(fraction: float) -> None:
        # Progress is reported outside the simulation lock: holding the first report keeps
        # the motion running (headless it would otherwise finish in a fraction of a second).
        if not started.is_set():
            started.set()
            proceed.wait(timeout=30)

    results = []
    runner = threading.Thread(
        target=lambda: results.append(
            sim.execute(_reach_out(sim, duration=20.0), on_progress=hold_first_report)
        )
    )
    runner.start()
    assert started.wait(timeout=30), "execution did not start"
    try:
        sim.capture_labels()  # another thread may use the simulation meanwhile...
        with pytest.raises(RuntimeError, match="another trajectory or gripper motion"):
            sim.close_gripper("left")  # ...but not start a second motion
        sim.interrupt()
    finally:
        proceed.set()
    runner.join(timeout=30)
    assert not runner.is_alive()
    assert results[0].status == "interrupted" and results[0].progress < 1.0


@pytest.mark.parametrize(
    ("names", "positions", "times", "message"),
    [
        (LEFT, np.zeros((2, 7)), [0.0, -1.0], "never decrease"),
        (LEFT, np.array([np.zeros(7), np.ones(7)]), [0.0, 0.0], "jumps"),
        (LEFT, np.zeros((2, 6)), [0.0, 1.0], "must be (N, J) = (2, 7)"),
        (LEFT, np.full((2, 7), np.nan), [0.0, 1.0], "finite"),
        (
            ("left_panda_joint9",),
            np.zeros((2, 1)),
            [0.0, 1.0],
            "no movable joint 'left_panda_joint9'",
        ),
        (("left_hand_joint",), np.zeros((2, 1)), [0.0, 1.0], "no movable joint"),
        (("left_panda_joint4",), np.ones((2, 1)), [0.0, 1.0], "outside its limits"),
        (("left_panda_joint1",), np.ones((2, 1)), [0.0, 1.0], "plan from the current joint"),
    ],
)
def test_malformed_trajectory_is_refused_before_moving(sim, names, positions, times, message):
    sim.reset()
    before = sim.joint_positions()
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        sim.execute(JointTrajectory(tuple(names), np.asarray(positions), np.asarray(times)))
    np.testing.assert_array_equal(sim.joint_positions(), before)


def test_motion_blocked_by_the_table_ends_not_settled(sim: Simulation, ik):
    sim.reset()
    above = ik(sim, "left", (0.55, 0.2, 0.90))
    assert sim.move_joints(above).ok
    into_table = ik(sim, "left", (0.55, 0.2, 0.65))  # 10 cm below the table top
    result = sim.move_joints(into_table, max_velocity=0.5)
    assert result.status == "not_settled" and not result.ok
    hand, _ = sim.link_pose("left_hand")
    assert hand[2] > sim.scene.table.top_z - 0.01, "the table stopped the hand"


def test_reset_returns_to_the_same_start(sim: Simulation):
    sim.reset()
    poses = {n: sim.object_pose(n)[0] for n in sim.object_names()}
    q = sim.joint_positions()
    sim.execute(_reach_out(sim))
    sim.set_object_pose("red_box", (0.6, 0.0, 0.9))
    sim.reset()
    np.testing.assert_allclose(sim.joint_positions(), q, atol=1e-3)
    for name, pos in poses.items():
        np.testing.assert_allclose(sim.object_pose(name)[0], pos, atol=1e-3)
    sim.reset(seed=5)
    moved = [np.linalg.norm(np.subtract(sim.object_pose(n)[0], p)) for n, p in poses.items()]
    assert max(moved) > 0.005, "another seed, other poses"
    sim.reset(seed=0)
