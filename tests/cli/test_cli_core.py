"""The ``sati`` console script: --version, core ping, argument errors."""

from __future__ import annotations

import re
import subprocess
import sys

from sati.version import __version__


def sati(*args: str, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "sati.cli.main", *args], capture_output=True, text=True, timeout=timeout, check=False)


def test_version() -> None:
    result = sati("--version")
    assert result.returncode == 0
    assert result.stdout.strip() == f"sati {__version__}"


def test_core_ping_prints_latency() -> None:
    result = sati("core", "ping", "--count", "5")
    assert result.returncode == 0, result.stderr
    assert re.search(r"ping: 5 round trips, median \d+ us", result.stdout), result.stdout


def test_core_ping_to_nothing_fails_clearly() -> None:
    from sati.bench.stats import free_tcp_port

    result = sati("core", "ping", "--endpoint", f"tcp://127.0.0.1:{free_tcp_port()}", "--timeout", "0.3")
    assert result.returncode == 1
    assert "core_timeout" in result.stderr


def test_bad_arguments_are_refused() -> None:
    result = sati("core", "ping", "--count", "0")
    assert result.returncode == 2
    assert "must be at least 1" in result.stderr
    assert sati("no-such-command").returncode == 2
