"""Goal-directed sequences on the real engine, judged by the simulator's true poses: blockers
move first, nothing moves before a confirmation, a displaced object repairs the plan."""

from __future__ import annotations

import math
import threading

from sati.engine import Session, State
from sati.tasks import ObjectPose, TargetPoses, TaskRunner, stack, suggest

#: How far from its target an object may end (m): the placing accuracy of the engine.
TOLERANCE = 0.025


def test_a_blocker_is_moved_first_and_the_goal_holds_in_truth(ready: Session, judge) -> None:
    purple, red = judge.start[judge.id("purple box")], judge.start[judge.id("red cube")]
    goal = TargetPoses((ObjectPose(red.id, purple.x, purple.y, 0.0),))  # where the purple box stands
    runner = TaskRunner(ready, goal)
    assert runner.plan.feasible, runner.plan.reason
    first = runner.plan.steps[0]
    assert (first.action, first.object_id) == ("pick", purple.id), [s.describe(judge.start) for s in runner.plan.steps]
    assert "purple box stands where red cube should go" in first.reason
    assert [s.object_id for s in runner.plan.steps[2:]] == [red.id, red.id]
    assert ready.history == [], "something moved before the confirmation"

    report = runner.confirm_all()

    assert report.status == "done", report.note
    assert all(e.ok and e.verified and e.confirmation == 1 for e in report.executed)
    truth = judge.truth()
    assert math.dist((truth[red.id].x, truth[red.id].y), (purple.x, purple.y)) < TOLERANCE
    assert truth.on_table(truth[red.id]) and goal.satisfied(truth)
    assert not truth.overlapping(truth[red.id].footprint(), 0.0, ignore=(red.id,)), "the blocker was not moved away"
    assert runner.interactions == 2


def test_a_displaced_object_repairs_the_plan_which_waits_for_confirmation(ready: Session, judge) -> None:
    red, blue = judge.id("red cube"), judge.id("blue box")
    runner = TaskRunner(ready, stack(red, blue))
    assert [s.action for s in runner.plan.steps] == ["pick", "stack"]

    report = runner.confirm_step()
    assert ready.state == State.TOOLED and report.status == "awaiting_confirmation"
    assert [e.step.action for e in report.executed] == ["pick"] and report.executed[0].verified
    held_suggestions = suggest(ready, k=5)
    assert any(s.action == "stack" and s.args["on_id"] == blue and s.feasible and "blue box" in s.reason
               for s in held_suggestions), held_suggestions

    # Someone moves the blue box between the steps.
    was = judge.truth()[blue]
    new_xy = (was.x + 0.06, was.y + 0.08)
    ready.sim.set_object_pose(judge.body("blue box"), (*new_xy, was.z))
    report = runner.confirm_step()

    assert len(report.executed) == 1, "a step ran on the old plan after the scene changed"
    assert report.status == "awaiting_confirmation" and "blue box moved" in report.note
    assert runner.repairs == 1 and [s.action for s in runner.plan.steps] == ["stack"]
    assert math.dist((runner.plan.start[blue].x, runner.plan.start[blue].y), new_xy) < 0.02, "not re-planned from what is seen"

    report = runner.confirm_all()
    assert report.status == "done", report.note
    truth = judge.truth()
    assert stack(red, blue).satisfied(truth)
    assert math.dist((truth[red].x, truth[red].y), new_xy) < TOLERANCE
    assert all(e.verified for e in report.executed) and runner.interactions == 4


def test_suggestions_are_ranked_concrete_and_checked(ready: Session, judge) -> None:
    suggestions = ready.suggest(k=3)
    assert 1 <= len(suggestions) <= 3
    assert [s.feasible for s in suggestions] == sorted((s.feasible for s in suggestions), reverse=True)
    for s in suggestions:
        name = judge.start[s.object_id].name
        assert s.action == "pick" and s.args == {"id": s.object_id} and name in s.reason
        assert s.feasible == ready.feasibility("pick", id=s.object_id)[0]
        if s.feasible:
            assert s.arm in ("left", "right")
    goal = stack(judge.id("red cube"), judge.id("blue box"))
    first = suggest(ready, goal=goal, k=2)[0]
    assert (first.action, first.args, first.feasible) == ("pick", {"id": judge.id("red cube")}, True)
    assert "red cube on blue box" in first.reason


def test_stop_mid_sequence_then_undo_each_leave_a_plan_waiting_for_confirmation(ready: Session, judge) -> None:
    red, blue = judge.id("red cube"), judge.id("blue box")
    start = judge.truth()[red]
    runner = TaskRunner(ready, stack(red, blue))
    moving = threading.Event()
    unsubscribe = ready.subscribe(lambda e: moving.set() if e.kind == "progress" and e.data["fraction"] > 0.1 else None)
    try:
        runner.confirm(all_steps=True)
        assert moving.wait(60), "the first step never started moving"
        report = runner.stop()
    finally:
        unsubscribe()
    assert report.status == "awaiting_confirmation" and "stopped by the operator" in report.note
    assert [(e.step.action, e.ok) for e in report.executed] == [("pick", False)]
    assert ready.state == State.READY
    assert math.dist((judge.truth()[red].x, judge.truth()[red].y), (start.x, start.y)) < TOLERANCE
    assert [s.action for s in runner.plan.steps] == ["pick", "stack"]

    report = runner.confirm_step()
    assert ready.state == State.TOOLED and report.executed[-1].verified
    report = runner.undo()
    assert ready.state == State.READY and report.status == "awaiting_confirmation"
    assert "undone" in report.note and [s.action for s in runner.plan.steps] == ["pick", "stack"]
    back = judge.truth()[red]
    assert math.dist((back.x, back.y), (start.x, start.y)) < TOLERANCE and judge.truth().on_table(back)
    assert runner.interactions == 5  # goal, confirm, stop, confirm, undo
