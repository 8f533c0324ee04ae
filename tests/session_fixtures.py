"""The shared engine-session fixtures: one Session (real core, real pybullet, headless) per test
module, and ``ready``, the same session reset to the scene as it starts. A conftest imports them
to offer them to its tests."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from sati.engine import Session, State


@pytest.fixture(scope="module")
def session() -> Iterator[Session]:
    with Session(scene="default", headless=True, seed=0) as s:
        yield s


@pytest.fixture()
def ready(session: Session) -> Session:
    """The shared session, in the ready state with the scene as it starts."""
    if session.state != State.READY or session.history:
        session.reset_scene()
    assert session.state == State.READY
    return session
