"""A goal the arms cannot reach is explained in plain words, with the object names."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from sati.engine import Session
from sati.tasks import PutInRegion, Region, TaskRunner, perceived, stack


@pytest.fixture(scope="module")
def far() -> Iterator[Session]:
    with Session(scene="far_reach", headless=True, seed=0) as s:
        yield s


def test_an_unreachable_goal_is_explained_and_nothing_moves(far: Session) -> None:
    layout, _ = perceived(far)
    near = next(o for o in layout.objects.values() if o.x < 0.8)
    distant = next(o for o in layout.objects.values() if o.x > 1.0)

    runner = TaskRunner(far, stack(distant.id, near.id))
    assert runner.status == "unreachable" and not runner.plan.steps
    assert "cannot be reached" in runner.plan.reason and distant.name in runner.plan.reason
    assert "out of reach" in runner.plan.reason
    with pytest.raises(RuntimeError, match="nothing to confirm"):
        runner.confirm()

    beyond = PutInRegion(near.id, Region(1.05, -0.1, 1.15, 0.1, "the far corner"))
    plan = TaskRunner(far, beyond).plan
    assert not plan.feasible and near.name in plan.reason and "out of reach" in plan.reason
    assert far.history == []


def test_a_goal_naming_an_unknown_object_says_so(far: Session) -> None:
    layout, _ = perceived(far)
    some = next(iter(layout.objects))
    plan = TaskRunner(far, stack("obj-99", some)).plan
    assert not plan.feasible and "obj-99" in plan.reason and "not on the table" in plan.reason


def test_the_task_panel_answers_bad_commands_in_plain_words(far: Session) -> None:
    from sati.tasks.panel import TaskPanel

    dut = TaskPanel(far)
    assert dut.handle("confirm_all") == {"type": "task_error", "message": "no goal has been stated"}
    assert "unknown task command" in dut.handle("explode")["message"]
    assert "unknown goal kind" in dut.handle("goal", {"kind": "fly"})["message"]
    assert "needs 'ids'" in dut.handle("goal", {"kind": "tower"})["message"]
    layout, _ = perceived(far)
    distant = next(o for o in layout.objects.values() if o.x > 1.0)
    near = next(o for o in layout.objects.values() if o.x < 0.8)
    task = dut.handle("goal", {"kind": "tower", "ids": [near.id, distant.id]})
    assert task["type"] == "task" and task["status"] == "unreachable" and distant.name in task["plan"]["reason"]
    assert "nothing to confirm" in dut.handle("confirm_all")["message"]
    suggestions = dut.handle("suggest")
    assert suggestions["type"] == "suggestions"
    assert {s["object_id"]: s["feasible"] for s in suggestions["items"] if s["action"] == "pick"}.get(near.id) is True
    assert far.history == []
