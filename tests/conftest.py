"""Shared fixtures: one real sati-core subprocess per test module, and the orphan check."""

from __future__ import annotations

import os
import signal
from collections.abc import Iterator

import pytest

from sati.core import CoreProcess
from testsupport import core_processes

# A shell starts a background job (a CI script run with `&`) with SIGINT ignored, and every child
# inherits that: the tests that press Ctrl-C on a child (SIGINT) would see it ignored. An
# installed handler is reset to the default on exec, over which a Python child installs its own
# KeyboardInterrupt handler, as when run from a terminal.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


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
