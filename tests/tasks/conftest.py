"""One engine Session (real core, real pybullet, headless) shared by the tests of a module, and
the simulator's truth for judging what the tasks did."""

from __future__ import annotations

import pytest

from sati.engine import Session
from sati.tasks import Layout, perceived
from sati.tasks.truth import match_bodies, true_layout
from session_fixtures import ready, session  # noqa: F401 - fixtures offered to this folder's tests


class Judge:
    """The simulator's true poses under the perceived ids (taken when the judge is made)."""

    def __init__(self, engine: Session) -> None:
        self.session = engine
        self.start, _ = perceived(engine)
        self.bodies = match_bodies(engine, self.start)

    def truth(self) -> Layout:
        return true_layout(self.session, self.bodies, self.start)

    def body(self, name: str) -> str:
        return self.bodies[self.id(name)]

    def id(self, name: str) -> str:
        return next(o.id for o in self.start.objects.values() if o.name == name)


@pytest.fixture()
def judge(ready: Session) -> Judge:  # noqa: F811 - the fixture imported above
    """A judge of the ready session's truth, matched to what is perceived now."""
    return Judge(ready)
