"""The one matching implementation shared by the engine's world model and ``sati perceive``."""

from __future__ import annotations

from sati.perception.tracking import AssociationParams, Track, Tracker, associate


def _track(x: float, y: float, size=(0.1, 0.06, 0.08), colour=(0.8, 0.1, 0.1)) -> Track:
    return Track(position=(x, y, 0.04), size=size, color=colour)


def test_ids_follow_objects_that_moved_a_little_and_swapped_order() -> None:
    dut = Tracker()
    first = dut.update([_track(0.0, 0.0), _track(0.3, 0.0, size=(0.2, 0.1, 0.2), colour=(0.1, 0.1, 0.8))])
    assert first == ["obj-1", "obj-2"]
    second = dut.update([_track(0.31, 0.01, size=(0.2, 0.1, 0.2), colour=(0.1, 0.1, 0.8)), _track(0.01, 0.0)])
    assert second == ["obj-2", "obj-1"]


def test_a_new_object_far_away_gets_a_new_id() -> None:
    dut = Tracker()
    dut.update([_track(0.0, 0.0)])
    assert dut.update([_track(0.0, 0.0), _track(1.0, 1.0)]) == ["obj-1", "obj-2"]
    assert dut.update([_track(2.0, 2.0)]) == ["obj-3"]  # obj-1 and obj-2 are gone, this is none of them


def test_expected_position_wins_over_the_last_seen_one() -> None:
    known = {"obj-1": _track(0.0, 0.0)}
    moved = [_track(0.4, 0.0)]
    assert associate(moved, known) == {}
    assert associate(moved, known, expected={"obj-1": (0.4, 0.0, 0.04)}) == {0: "obj-1"}
    strict = AssociationParams(max_cost=0.1)
    assert associate([_track(0.02, 0.0)], known, params=strict) == {}


def test_viewpoint_gives_up_unless_it_is_the_identity_or_pcls_optical_flip() -> None:
    import numpy as np

    from sati.perception.viewpoint import viewpoint_up

    assert viewpoint_up((0, 0, 0, 1, 0, 0, 0)) is None
    assert viewpoint_up((0, 0, 0, 0, 1, 0, 0)) is None
    # A camera whose optical z is world +y and optical -y is world +z (x-rotation by -90 deg).
    c = np.sqrt(0.5)
    np.testing.assert_allclose(viewpoint_up((0, 0, 0, c, -c, 0, 0)), [0, -1, 0], atol=1e-6)
