"""One engine Session (real core, real pybullet, headless) shared by the tests of a module."""

from session_fixtures import ready, session  # noqa: F401 - fixtures offered to this folder's tests
