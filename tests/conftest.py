"""Shared fixtures: one real sati-core subprocess per test module, and the orphan check."""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest

from sati.core import CoreProcess
from testsupport import core_processes


@pytest.fixture(scope="module")
def core() -> Iterator[CoreProcess]:
    """A real sati-core subprocess shared by the tests of one module."""
    with CoreProcess() as process:
        yield process


@pytest.fixture(scope="session", autouse=True)
def no_orphan_cores() -> Iterator[None]:
    """After the session, no sati-core started by this test process may be left running."""
    before = set(core_processes())
    yield
    me = os.getpid()
    left = {pid: ppid for pid, ppid in core_processes().items() if pid not in before and ppid in (me, 1)}
    assert not left, f"sati-core processes left running after the tests: {left}"
