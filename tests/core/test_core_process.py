"""The Python client against the real sati-core subprocess: handshake, errors, crashes, hangs."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time

import pytest

from sati import CoreDied, CoreError, CoreTimeout, CoreUnavailable
from sati.core import Core, CoreProcess
from sati.protocol.schema import load_schema
from sati.version import __version__
from testsupport import wait_until


def test_hello_reports_versions_and_every_schema_op(core: CoreProcess) -> None:
    info = core.hello()
    assert info["protocol_version"] == load_schema().protocol_version
    assert info["core_version"] == __version__
    assert sorted(info["capabilities"]) == sorted(load_schema().ops), "an op exists on one side only"
    assert info["pid"] == core.pid


def test_ping_round_trips_a_payload(core: CoreProcess) -> None:
    payload = os.urandom(640 * 480 * 12)
    result = core.ping(payload, echo=True)
    assert result["payload_bytes"] == len(payload)
    assert result["payload"] == payload
    assert core.ping()["payload_bytes"] == 0


def test_error_reply_becomes_core_error_and_core_keeps_serving(core: CoreProcess) -> None:
    core._validate = False  # send the bad request as is, so that the core (not the client) refuses it
    try:
        with pytest.raises(CoreError) as info:
            core.request("ping", {"echo": 3})
    finally:
        core._validate = True
    assert info.value.code == "invalid_argument"
    assert "args.echo" in info.value.message
    assert core.ping()["payload_bytes"] == 0


def test_client_refuses_bad_arguments_before_sending(core: CoreProcess) -> None:
    with pytest.raises(ValueError, match="field 'args.payload' must be bin"):
        core.request("ping", {"payload": "not bytes"})


def test_kill_9_between_requests_is_reported_and_next_call_restarts(core: CoreProcess) -> None:
    old_pid, old_generation = core.pid, core.generation
    assert old_pid is not None
    os.kill(old_pid, signal.SIGKILL)
    assert core._process is not None
    core._process.wait(timeout=5)  # the kernel has finished the kill (all threads gone)
    with pytest.raises(CoreDied, match=r"died \(signal 9\); restarted it"):
        core.ping()
    assert core.ping()["payload_bytes"] == 0
    assert core.pid != old_pid
    assert core.generation == old_generation + 1


def test_kill_9_during_a_request_fails_that_request_fast(core: CoreProcess) -> None:
    pid = core.pid
    assert pid is not None
    os.kill(pid, signal.SIGSTOP)  # the request below waits on a stopped core ...
    killer = threading.Timer(0.3, os.kill, args=(pid, signal.SIGKILL))  # ... that then dies
    killer.start()
    start = time.monotonic()
    with pytest.raises(CoreDied, match="died"):
        core.ping(timeout=10.0)
    killer.join()
    assert time.monotonic() - start < 3.0, "death was not noticed before the request timed out"
    assert core.ping()["payload_bytes"] == 0  # reported once; the next call works on a new core
    assert core.pid != pid


def test_hung_core_times_out_and_is_replaced() -> None:
    with CoreProcess(timeout=0.5) as dut:
        hung_pid = dut.pid
        assert hung_pid is not None
        os.kill(hung_pid, signal.SIGSTOP)
        try:
            start = time.monotonic()
            with pytest.raises(CoreTimeout, match="did not answer 'ping' within 0.5 s"):
                dut.ping()
            assert time.monotonic() - start < 3.0
        finally:
            try:
                os.kill(hung_pid, signal.SIGCONT)
            except ProcessLookupError:
                pass
        assert dut.ping()["payload_bytes"] == 0
        assert dut.pid != hung_pid
        assert wait_until(lambda: not os.path.exists(f"/proc/{hung_pid}") or _is_zombie(hung_pid), 5.0)


def _is_zombie(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] == "Z"
    except OSError:
        return True


def test_missing_binary_gives_a_clear_error(tmp_path) -> None:
    with pytest.raises(CoreUnavailable, match="cannot start"):
        CoreProcess(binary=tmp_path / "no-such-sati-core")


def test_connect_to_a_running_core_over_tcp(core: CoreProcess) -> None:
    from sati.bench.stats import free_tcp_port

    endpoint = f"tcp://127.0.0.1:{free_tcp_port()}"
    process = subprocess.Popen([str(core.binary), "--endpoint", endpoint, "--log-level", "error"])
    try:
        with Core.connect(endpoint, connect_timeout=10.0) as client:
            assert client.ping()["payload_bytes"] == 0
            client.shutdown()
        assert process.wait(timeout=5) == 0
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()


def test_connect_to_nothing_times_out() -> None:
    from sati.bench.stats import free_tcp_port

    with pytest.raises(CoreTimeout):
        Core.connect(f"tcp://127.0.0.1:{free_tcp_port()}", connect_timeout=0.3)


def test_core_refuses_remote_bind_without_flag(core: CoreProcess) -> None:
    result = subprocess.run(
        [str(core.binary), "--endpoint", "tcp://0.0.0.0:5999"], capture_output=True, text=True, timeout=10, check=False
    )
    assert result.returncode == 1
    assert "without --allow-remote" in result.stderr


def test_core_exits_when_its_parent_is_killed(tmp_path) -> None:
    """A parent killed with SIGKILL runs no cleanup; the core must notice and exit by itself."""
    pid_file = tmp_path / "core.pid"
    script = (
        "import sys, time\n"
        "from sati.core import CoreProcess\n"
        "core = CoreProcess()\n"
        f"open({str(pid_file)!r}, 'w').write(str(core.pid))\n"
        "time.sleep(60)\n"
    )
    parent = subprocess.Popen([sys.executable, "-c", script])
    try:
        assert wait_until(lambda: pid_file.exists() and pid_file.read_text().strip() != "", 20.0)
        core_pid = int(pid_file.read_text())
        assert os.path.exists(f"/proc/{core_pid}")
        parent.send_signal(signal.SIGKILL)
        parent.wait(timeout=5)
        assert wait_until(lambda: not os.path.exists(f"/proc/{core_pid}") or _is_zombie(core_pid), 5.0), (
            "sati-core outlived its killed parent"
        )
    finally:
        if parent.poll() is None:
            parent.kill()
            parent.wait()


def test_interrupted_parent_leaves_no_core(tmp_path) -> None:
    """Ctrl-C (SIGINT) in the parent: the context manager stops the core before exit."""
    pid_file = tmp_path / "core.pid"
    script = (
        "import time\n"
        "from sati.core import CoreProcess\n"
        "with CoreProcess() as core:\n"
        f"    open({str(pid_file)!r}, 'w').write(str(core.pid))\n"
        "    time.sleep(60)\n"
    )
    parent = subprocess.Popen([sys.executable, "-c", script], stderr=subprocess.DEVNULL)
    try:
        assert wait_until(lambda: pid_file.exists() and pid_file.read_text().strip() != "", 20.0)
        core_pid = int(pid_file.read_text())
        parent.send_signal(signal.SIGINT)
        parent.wait(timeout=10)
        assert wait_until(lambda: not os.path.exists(f"/proc/{core_pid}") or _is_zombie(core_pid), 3.0)
    finally:
        if parent.poll() is None:
            parent.kill()
            parent.wait()


def test_log_levels_control_what_the_core_writes_to_stderr(core: CoreProcess, tmp_path) -> None:
    bad = subprocess.run([str(core.binary), "--log-level", "loud"], capture_output=True, text=True, timeout=10,
                         check=False)
    assert bad.returncode == 2
    assert "unknown log level 'loud'" in bad.stderr
    endpoint = f"ipc://{tmp_path}/debug.sock"
    process = subprocess.Popen([str(core.binary), "--endpoint", endpoint, "--log-level", "debug"],
                               stderr=subprocess.PIPE, text=True)
    try:
        with Core.connect(endpoint, connect_timeout=10.0) as client:
            client.ping()
            client.shutdown()
        _, stderr = process.communicate(timeout=10)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert "sati-core DEBUG op ping" in stderr
    assert "sati-core INFO serving protocol 1 on " + endpoint in stderr
