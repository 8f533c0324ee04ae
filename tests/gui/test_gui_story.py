"""The log's story of the actions (``sati.gui.action_story``): start and outcome lines, the time
taken, retries folded, each failure once, the operator's Stop and Undo told as such."""

from __future__ import annotations

from sati.gui.action_story import ActionStory, LogLine, is_operator_outcome

NAMES = {"obj-1": "red cube", "obj-2": "blue box"}


def _dut(held: str | None = None, last: str | None = None) -> ActionStory:
    return ActionStory(lambda i: NAMES.get(i, i), lambda: held, lambda: last)


def test_success_logs_one_start_and_one_outcome_with_the_time() -> None:
    dut = _dut()
    lines = dut.started("pick", {"id": "obj-1"})
    lines += dut.finished("pick", {"ok": True, "attempts": 1, "timings": {"total_s": 3.24}})
    assert [(ln.level, ln.message) for ln in lines] == [
        ("info", "Pick red cube: started"), ("info", "Pick red cube: done in 3.2 s")]


def test_retries_fold_into_one_counted_line() -> None:
    dut = _dut()
    lines = dut.started("push", {"id": "obj-2"})
    for k in range(7):
        lines += dut.engine_line("info", f"planning the approach with the left arm failed (attempt {k}); retrying")
    lines += dut.finished("push", {"ok": True, "attempts": 8, "timings": {"total_s": 9.0}})
    shown: list[str] = []
    for ln in lines:  # what a panel shows: a line that replaces takes the last one's place
        if ln.replaces:
            shown.pop()
        shown.append(ln.message)
    assert len(shown) == 3, shown
    assert shown[1].endswith("(×7)") and "retrying" in shown[1]
    assert shown[2] == "Push blue box: done in 9.0 s (after 8 attempts)"


def test_a_failure_is_logged_once_with_its_reason() -> None:
    dut = _dut(held="red cube")
    reason = "the target is on top of blue box"
    lines = dut.started("place", {"x": 0.5, "y": 0.0, "yaw": 0.0})
    lines += dut.engine_line("error", f"place failed: {reason}")  # the engine repeats the outcome
    lines += dut.finished("place", {"ok": False, "error": {"code": "target_occupied", "message": reason},
                                    "timings": {"total_s": 0.5}})
    errors = [ln for ln in lines if ln.level == "error"]
    assert [ln.message for ln in errors] == [f"Place red cube: failed in 0.5 s: {reason}"]


def test_the_operators_stop_and_undo_are_not_failures() -> None:
    dut = _dut()
    stopped = {"ok": False, "error": {"code": "interrupted", "message": "pick was stopped by the operator"}}
    undone = {"ok": False, "error": {"code": "undone", "message": "pick was stopped and reverted by undo"}}
    lines = dut.started("pick", {"id": "obj-1"}) + dut.finished("pick", stopped)
    lines += dut.started("pick", {"id": "obj-1"}) + dut.engine_line("info", undone["error"]["message"])
    lines += dut.finished("pick", undone)
    assert all(ln.level == "info" for ln in lines), lines
    assert lines[1] == LogLine("info", "Pick red cube: stopped as you asked")
    assert lines[-1] == LogLine("info", "Pick red cube: undone as you asked")
    assert len(lines) == 4  # the engine's repeat of the undo message is folded into the outcome
    assert is_operator_outcome(stopped) and is_operator_outcome(undone)
    assert not is_operator_outcome({"ok": False, "error": {"code": "unreachable", "message": "x"}})


def test_undo_names_what_it_reverts_and_stack_its_orientation() -> None:
    assert _dut(last="place").describe("undo", {}) == "Undo the place"
    assert _dut(held="red cube").describe("stack", {"on_id": "obj-2", "orientation": 1}) == \
        "Stack red cube on blue box (turned 90°)"
    assert _dut(held="orange stick").describe("use_as_tool", {"target_id": "obj-2"}) == \
        "Push blue box with orange stick"
