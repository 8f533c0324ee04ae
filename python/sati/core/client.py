"""The client side of the core protocol: one DEALER socket, one request at a time."""

from __future__ import annotations

import itertools
import threading
import time
from typing import Any

import msgpack
import zmq

from sati.errors import CoreError, CoreTimeout, CoreUnavailable
from sati.protocol.schema import Schema, load_schema
from sati.protocol.validate import validate_request_args
from sati.version import __version__

#: Frames at least this large are sent and received without a copy; smaller ones are copied,
#: which pyzmq does faster than it sets up a zero-copy frame.
ZERO_COPY_MIN_BYTES = 65536

#: How often a waiting request wakes to check that the core is still alive, in seconds.
_POLL_SLICE_S = 0.05


class Transport:
    """Sends requests to a core over ZeroMQ and returns their results.

    Every request carries the protocol version, an ``op`` and a fresh ``id``; replies with
    another id (late answers to a request that timed out) are dropped. Thread-safe: requests
    from several threads are serialized.
    """

    def __init__(self, endpoint: str, *, timeout: float = 30.0, validate: bool = True) -> None:
        """
        Args:
            endpoint: ZeroMQ endpoint of the core, e.g. ``"tcp://127.0.0.1:5757"``.
            timeout: default time limit of one request, in seconds.
            validate: check arguments against the schema before sending.
        """
        self.endpoint = endpoint
        self.timeout = timeout
        self.schema: Schema = load_schema()
        self._validate = validate
        self._context = zmq.Context.instance()
        self._socket: zmq.Socket | None = None
        self._ids = itertools.count(1)
        self._lock = threading.RLock()

    # -- socket ------------------------------------------------------------------------------

    def _open_socket(self) -> zmq.Socket:
        socket = self._context.socket(zmq.DEALER)
        socket.setsockopt(zmq.LINGER, 0)
        socket.setsockopt(zmq.SNDTIMEO, 2000)
        # A blocking receive that wakes every slice to check the deadline and the core's health;
        # cheaper per request than a poll followed by a receive.
        socket.setsockopt(zmq.RCVTIMEO, int(_POLL_SLICE_S * 1000))
        socket.connect(self.endpoint)
        return socket

    def _reset_socket(self) -> None:
        """Drops the socket (and anything queued on it); the next request opens a new one."""
        if self._socket is not None:
            self._socket.close(linger=0)
            self._socket = None

    def close(self) -> None:
        """Closes the socket. The object may not be used afterwards."""
        with self._lock:
            self._reset_socket()

    # -- hooks for an owned process -----------------------------------------------------------

    def _before_request(self) -> None:
        """Called before each request (CoreProcess restarts a dead core here)."""

    def _check_alive(self) -> None:
        """Called while waiting for a reply; raises CoreDied when the core is known dead."""

    def _on_timeout(self) -> None:
        """Called after a request timed out (CoreProcess kills the hung core here)."""

    # -- requests ----------------------------------------------------------------------------

    def request(self, op: str, args: dict[str, Any] | None = None, *, timeout: float | None = None) -> dict[str, Any]:
        """Sends one request and waits for its reply.

        Args:
            op: the op name (see docs/protocol.md).
            args: the op's arguments; numpy arrays must already be lowered to lists or bytes.
            timeout: seconds to wait; the transport's default when None.

        Returns:
            The reply's ``result`` map.

        Raises:
            sati.protocol.validate.ValidationError: the arguments do not match the schema.
            CoreError: the core replied with an error (``code``, ``message``).
            CoreTimeout: no reply within ``timeout``.
            CoreDied: the core process exited while the request was in flight.
        """
        args = {} if args is None else args
        if self._validate:
            validate_request_args(self.schema, op, args)
        limit = self.timeout if timeout is None else timeout
        with self._lock:
            self._before_request()
            if self._socket is None:
                self._socket = self._open_socket()
            request_id = next(self._ids)
            frame = {"protocol": self.schema.protocol_version, "id": request_id, "op": op, "args": args}
            try:
                data = msgpack.packb(frame, use_bin_type=True)
                self._socket.send(data, copy=len(data) < ZERO_COPY_MIN_BYTES)
            except zmq.Again:
                self._reset_socket()
                raise CoreTimeout(f"could not send '{op}' to the core at {self.endpoint}") from None
            reply = self._wait_for(request_id, op, limit)
        if not reply.get("ok", False):
            error = reply.get("error") or {}
            raise CoreError(str(error.get("code", "internal")), str(error.get("message", "no message")))
        return reply.get("result", {})

    def _wait_for(self, request_id: int, op: str, limit: float) -> dict[str, Any]:
        assert self._socket is not None
        deadline = time.monotonic() + limit
        while True:
            try:
                frame = self._socket.recv(copy=False)
            except zmq.Again:
                frame = None
            if frame is not None:
                reply = msgpack.unpackb(frame.buffer, raw=False)  # zero-copy read
                if isinstance(reply, dict) and reply.get("id") == request_id:
                    return reply
                continue  # a late reply to an earlier, timed-out request
            if time.monotonic() >= deadline:
                self._reset_socket()
                self._on_timeout()
                raise CoreTimeout(f"the core did not answer '{op}' within {limit:g} s")
            try:
                self._check_alive()
            except CoreError:
                self._reset_socket()
                raise

    def handshake(self, timeout: float | None = None) -> dict[str, Any]:
        """Calls ``hello`` and checks the protocol and core versions.

        Raises:
            CoreUnavailable: the core speaks another protocol version or is another release.
        """
        try:
            info = self.request("hello", timeout=timeout)
        except CoreError as e:
            if e.code == "version_mismatch":
                raise CoreUnavailable(f"the core at {self.endpoint} refused our protocol: {e.message}") from e
            raise
        if info["protocol_version"] != self.schema.protocol_version:
            raise CoreUnavailable(
                f"the core at {self.endpoint} speaks protocol {info['protocol_version']}, "
                f"this client speaks {self.schema.protocol_version}"
            )
        if info["core_version"] != __version__:
            raise CoreUnavailable(
                f"the core at {self.endpoint} is version {info['core_version']}, this client is {__version__}; "
                "rebuild the core (make build) or install the matching client"
            )
        return info
