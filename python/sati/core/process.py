"""Starting, watching and restarting the ``sati-core`` subprocess."""

from __future__ import annotations

import atexit
import logging
import os
import shutil
import signal
import subprocess
import tempfile
import threading
import weakref
from pathlib import Path
from typing import Any, Self

from sati.core.client import Transport
from sati.errors import CoreDied, CoreUnavailable

_log = logging.getLogger("sati.core")

#: Every live CoreProcess, so that interpreter exit stops them all.
_LIVE: weakref.WeakSet[CoreProcess] = weakref.WeakSet()


def find_core_binary() -> Path:
    """Locates ``sati-core``: ``$SATI_CORE_BIN``, the repository's ``build/``, then ``$PATH``.

    Raises:
        CoreUnavailable: no binary was found (the message says where it looked).
    """
    override = os.environ.get("SATI_CORE_BIN")
    if override:
        path = Path(override)
        if not (path.is_file() and os.access(path, os.X_OK)):
            raise CoreUnavailable(f"SATI_CORE_BIN={override} is not an executable file")
        return path
    repo_build = Path(__file__).resolve().parents[3] / "build" / "cpp" / "sati-core"
    if repo_build.is_file():
        return repo_build
    on_path = shutil.which("sati-core")
    if on_path:
        return Path(on_path)
    raise CoreUnavailable(
        f"sati-core was not found (looked at $SATI_CORE_BIN, {repo_build} and $PATH); "
        "build it with `make build` or set SATI_CORE_BIN"
    )


class CoreProcess(Transport):
    """A ``sati-core`` subprocess owned by this Python process, and the client that talks to it.

    The core binds an ``ipc://`` socket in a private (0700) runtime directory and exits by
    itself when this process is gone. A core that dies or hangs is detected and restarted on
    the next request; the request in flight fails with CoreDied or CoreTimeout. Use it as a
    context manager, or call close().

    Example:
        with CoreProcess() as core:
            print(core.ping())
    """

    def __init__(
        self,
        binary: str | os.PathLike[str] | None = None,
        *,
        log_level: str = "warn",
        endpoint: str | None = None,
        timeout: float = 30.0,
        start_timeout: float = 15.0,
    ) -> None:
        """
        Args:
            binary: path of sati-core; found by find_core_binary() when None.
            log_level: the core's stderr log level (debug, info, warn, error); its lines are
                forwarded to the ``sati.core`` logger.
            endpoint: where the core binds; a private ``ipc://`` socket when None (a
                loopback ``tcp://127.0.0.1:PORT`` is useful for benchmarks).
            timeout: default time limit of a request, in seconds.
            start_timeout: time limit for the core to answer ``hello`` after starting.

        Raises:
            CoreUnavailable: the binary is missing, does not start, or is another version.
        """
        self.binary = Path(binary) if binary is not None else find_core_binary()
        self._runtime_dir = Path(tempfile.mkdtemp(prefix="sati-core-"))
        os.chmod(self._runtime_dir, 0o700)
        super().__init__(endpoint or f"ipc://{self._runtime_dir}/core.sock", timeout=timeout)
        self.log_level = log_level
        self.start_timeout = start_timeout
        self.restarts = 0
        #: Increments at every (re)start: a client that loaded state into the core (a robot, a
        #: scene) compares it to know when that state was lost and must be sent again.
        self.generation = 0
        self._death_reported = False
        self._process: subprocess.Popen[bytes] | None = None
        self._closed = False
        _LIVE.add(self)
        self._start()

    # -- lifecycle ---------------------------------------------------------------------------

    @property
    def pid(self) -> int | None:
        """The core's process id, or None when it is not running."""
        return self._process.pid if self._process is not None else None

    def _start(self) -> None:
        command = [
            str(self.binary),
            "--endpoint", self.endpoint,
            "--parent-pid", str(os.getpid()),
            "--log-level", self.log_level,
        ]
        try:
            self._process = subprocess.Popen(
                command, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
            )
        except OSError as e:
            raise CoreUnavailable(f"cannot start {self.binary}: {e}") from e
        self.generation += 1
        self._death_reported = False
        threading.Thread(target=_forward_stderr, args=(self._process,), daemon=True, name="sati-core-log").start()
        try:
            self.info: dict[str, Any] = self.handshake(timeout=self.start_timeout)
        except Exception:
            self._kill()
            raise

    def _kill(self) -> None:
        self._reset_socket()
        process, self._process = self._process, None
        if process is None:
            return
        if process.poll() is None:
            process.send_signal(signal.SIGTERM)
            try:
                process.wait(timeout=2.0)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        if process.stderr is not None:
            process.stderr.close()

    def restart(self) -> None:
        """Stops the core (if running) and starts a fresh one."""
        with self._lock:
            self._kill()
            self.restarts += 1
            _log.warning("restarting sati-core (restart %d)", self.restarts)
            self._start()

    def close(self) -> None:
        """Stops the core and removes its runtime directory. Idempotent."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            self._kill()
            shutil.rmtree(self._runtime_dir, ignore_errors=True)
            _LIVE.discard(self)

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # noqa: BLE001, S110 -- nothing may escape a finalizer
            pass

    # -- Transport hooks ---------------------------------------------------------------------

    def _before_request(self) -> None:
        if self._closed:
            raise CoreUnavailable("this CoreProcess is closed")
        if self._process is None or self._process.poll() is not None:
            description = self._describe_death()
            reported = self._death_reported
            self.restart()
            if not reported:
                raise CoreDied(
                    f"{description}; restarted it (pid {self.pid}): state loaded into the old core "
                    "(robot, scene) is gone"
                )

    def _describe_death(self) -> str:
        if self._process is None:
            return "sati-core was stopped"
        code = self._process.returncode
        reason = f"signal {-code}" if code < 0 else f"exit code {code}"
        return f"sati-core (pid {self._process.pid}) died ({reason})"

    def _check_alive(self) -> None:
        if self._process is not None and self._process.poll() is not None:
            self._death_reported = True
            raise CoreDied(f"{self._describe_death()}; it will be restarted on the next request")

    def _on_timeout(self) -> None:
        # A core that does not answer in time is presumed hung: kill it so the next request
        # gets a fresh one instead of queueing behind the stuck request.
        _log.warning("sati-core did not answer in time; killing it")
        self._kill()
        self._death_reported = True  # the caller got CoreTimeout; the next request restarts quietly


def _forward_stderr(process: subprocess.Popen[bytes]) -> None:
    """Forwards the core's stderr lines to the ``sati.core`` logger at their level."""
    assert process.stderr is not None
    try:
        for raw in process.stderr:
            line = raw.decode(errors="replace").rstrip()
            level = logging.INFO
            for name, value in (("ERROR", logging.ERROR), ("WARN", logging.WARNING), ("DEBUG", logging.DEBUG)):
                if f" {name} " in line:
                    level = value
                    break
            _log.log(level, "%s", line)
    except (ValueError, OSError):
        pass  # the pipe was closed by _kill


@atexit.register
def _stop_all() -> None:
    for core in list(_LIVE):
        core.close()
